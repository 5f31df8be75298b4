/* doppel-capd - the Doppel capture daemon (see firmware/src/app/daemon.h). */
#include <stddef.h>

#include "app/daemon.h"

int main(int argc, char **argv)
{
	return daemon_run(argc, argv, NULL);
}
