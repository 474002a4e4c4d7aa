// Error types are header-only; this unit keeps their vtables in one place.
#include "freecover/error.hpp"
