#include "freecover/planner.hpp"
