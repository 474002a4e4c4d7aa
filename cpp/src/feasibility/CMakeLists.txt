target_sources(freecover PRIVATE task_constraints.cpp jcell_search.cpp continuation.cpp feasibility_checker.cpp)
