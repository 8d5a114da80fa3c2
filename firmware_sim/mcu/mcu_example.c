/* mcu_example.c: example_firmware.c on the emulated board. The board's reset handler runs
 * mcu_main (mcu_board.h); the example is a firmware's own main, unchanged, so this calls it. */
#include "mcu_board.h"

int main(void);

int mcu_main(void) { return main(); }
