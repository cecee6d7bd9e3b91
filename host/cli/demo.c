/* cgrid demo: placeholder until the control-grid model lands. */
#include <stdio.h>

#include "cli.h"

int cli_demo(int argc, char **argv) { return cli_info(1, argv); }
