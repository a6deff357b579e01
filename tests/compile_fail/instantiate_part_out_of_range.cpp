// expect: ACTTOK_INSTANTIATE_PARADIGMS_PART\(k, n\) needs 0 <= k < n
// Part 2 of 2 does not exist (the parts are 0 and 1): it would compile no paradigm, and the program would then miss
// the ones its author meant it to hold.
#include "acttok/extern_templates.hpp"

ACTTOK_INSTANTIATE_PARADIGMS_PART(2, 2);

int main() { return 0; }
