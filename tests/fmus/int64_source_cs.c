/* Test FMU (FMI 3.0 CS): sends Int64 and UInt64 extremes (int64_pair.h). */
#define SINK 0
#define TOKEN "{9a3e51c0-2b7d-4f86-a1c4-64e0b5d2f7a1}"
#include "int64_pair.h"
