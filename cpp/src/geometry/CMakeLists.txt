target_sources(freecover PRIVATE)
