/* Test FMU (FMI 3.0 CS): receives Int64 and UInt64 values and counts those that differ
 * from the expected ones (int64_pair.h). */
#define SINK 1
#define TOKEN "{4c7d2e90-8f1b-4a35-b6e2-91d0a3c5e8f4}"
#include "int64_pair.h"
