target_sources(freecover PRIVATE
  spray_model.cpp
  coat_simulator.cpp
  coat_statistics.cpp)
