/* sd_notify datagrams: what arrives on a socket named by $NOTIFY_SOCKET
 * (path and abstract), nothing sent outside systemd, bad socket names,
 * and the watchdog interval from $WATCHDOG_USEC / $WATCHDOG_PID. */
#define _GNU_SOURCE
#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "../common/check.h"
#include "hal/linux/notify.h"

static int bind_socket(const char *name, int abstract)
{
	struct sockaddr_un sa;
	int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	size_t len = strlen(name);
	memset(&sa, 0, sizeof(sa));
	sa.sun_family = AF_UNIX;
	memcpy(sa.sun_path + (abstract ? 1 : 0), name, len);
	if (bind(fd, (struct sockaddr *)&sa,
		 (socklen_t)(offsetof(struct sockaddr_un, sun_path) + len + (abstract ? 1 : 0))) < 0) {
		perror("bind");
		exit(1);
	}
	return fd;
}

static void expect(int fd, const char *prefix)
{
	char buf[600];
	ssize_t n = recv(fd, buf, sizeof(buf) - 1, MSG_DONTWAIT);
	CHECK(n > 0);
	if (n <= 0)
		return;
	buf[n] = '\0';
	if (strncmp(buf, prefix, strlen(prefix)) != 0)
		fprintf(stderr, "got '%s', expected '%s...'\n", buf, prefix);
	CHECK(strncmp(buf, prefix, strlen(prefix)) == 0);
}

int main(void)
{
	char dir[] = "/tmp/doppel_notify_XXXXXX", path[128], abs_name[64], env[80];
	int fd;

	check_case = "outside systemd";
	unsetenv("NOTIFY_SOCKET");
	CHECK_EQ_INT(notify_ready(), 0);

	check_case = "path socket";
	if (!mkdtemp(dir))
		return 1;
	snprintf(path, sizeof(path), "%s/notify", dir);
	fd = bind_socket(path, 0);
	setenv("NOTIFY_SOCKET", path, 1);
	CHECK_EQ_INT(notify_ready(), 0);
	expect(fd, "READY=1");
	CHECK_EQ_INT(notify_watchdog(), 0);
	expect(fd, "WATCHDOG=1");
	CHECK_EQ_INT(notify_reloading(), 0);
	expect(fd, "RELOADING=1\nMONOTONIC_USEC=");
	CHECK_EQ_INT(notify_status("streaming 100 fps\n3 cameras"), 0);
	expect(fd, "STATUS=streaming 100 fps 3 cameras");
	CHECK_EQ_INT(notify_stopping(), 0);
	expect(fd, "STOPPING=1");
	close(fd);
	unlink(path);
	check_case = "socket gone";
	CHECK(notify_ready() < 0);

	check_case = "abstract socket";
	snprintf(abs_name, sizeof(abs_name), "doppel-notify-%d", (int)getpid());
	fd = bind_socket(abs_name, 1);
	snprintf(env, sizeof(env), "@%s", abs_name);
	setenv("NOTIFY_SOCKET", env, 1);
	CHECK_EQ_INT(notify_ready(), 0);
	expect(fd, "READY=1");
	close(fd);

	check_case = "relative path";
	setenv("NOTIFY_SOCKET", "relative/sock", 1);
	CHECK_EQ_INT(notify_ready(), -EINVAL);
	unsetenv("NOTIFY_SOCKET");

	check_case = "watchdog interval";
	unsetenv("WATCHDOG_USEC");
	unsetenv("WATCHDOG_PID");
	CHECK_EQ_INT(notify_watchdog_usec(), 0);
	setenv("WATCHDOG_USEC", "20000000", 1);
	CHECK_EQ_INT(notify_watchdog_usec(), 20000000);
	snprintf(env, sizeof(env), "%d", (int)getpid());
	setenv("WATCHDOG_PID", env, 1);
	CHECK_EQ_INT(notify_watchdog_usec(), 20000000);
	setenv("WATCHDOG_PID", "1", 1); /* meant for another process */
	CHECK_EQ_INT(notify_watchdog_usec(), 0);
	unsetenv("WATCHDOG_PID");
	setenv("WATCHDOG_USEC", "12x", 1);
	CHECK_EQ_INT(notify_watchdog_usec(), 0);
	rmdir(dir);
	return check_exit("firmware_notify_test");
}
