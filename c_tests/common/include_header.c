/* Compiles meshseal.h alone (the C89 refusal test). */
#include "meshseal.h"
int main(void) { return 0; }
