/* notify.c - sd_notify(3) datagrams (see notify.h). */
#define _GNU_SOURCE
#include "hal/linux/notify.h"

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

int notify_send(const char *state)
{
	const char *path = getenv("NOTIFY_SOCKET");
	struct sockaddr_un sa;
	size_t plen, slen = strlen(state);
	socklen_t alen;
	ssize_t n;
	int fd, rc = 0;

	if (!path || !path[0])
		return 0;
	plen = strlen(path);
	/* "/path" or "@abstract"; the terminating NUL is not needed. */
	if ((path[0] != '/' && path[0] != '@') || plen > sizeof(sa.sun_path))
		return -EINVAL;
	memset(&sa, 0, sizeof(sa));
	sa.sun_family = AF_UNIX;
	memcpy(sa.sun_path, path, plen);
	if (path[0] == '@')
		sa.sun_path[0] = '\0';
	alen = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + plen);
	fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0)
		return -errno;
	n = sendto(fd, state, slen, MSG_NOSIGNAL, (struct sockaddr *)&sa, alen);
	if (n < 0)
		rc = -errno;
	else if ((size_t)n != slen)
		rc = -EIO;
	close(fd);
	return rc;
}

int notify_ready(void)
{
	return notify_send("READY=1");
}

int notify_reloading(void)
{
	/* MONOTONIC_USEC lets systemd >= 253 pair it with the READY=1 that
	 * ends the reload (Type=notify-reload); older ones ignore it. */
	char buf[64];
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	snprintf(buf, sizeof(buf), "RELOADING=1\nMONOTONIC_USEC=%llu",
		 (unsigned long long)ts.tv_sec * 1000000ull + (unsigned long long)ts.tv_nsec / 1000);
	return notify_send(buf);
}

int notify_stopping(void)
{
	return notify_send("STOPPING=1");
}

int notify_watchdog(void)
{
	return notify_send("WATCHDOG=1");
}

int notify_status(const char *text)
{
	char buf[512];
	int n = snprintf(buf, sizeof(buf), "STATUS=%s", text);
	if (n < 0)
		return -EINVAL;
	for (char *p = buf; *p; p++) /* one line: a newline would start a new assignment */
		if (*p == '\n')
			*p = ' ';
	return notify_send(buf);
}

uint64_t notify_watchdog_usec(void)
{
	const char *usec = getenv("WATCHDOG_USEC"), *pid = getenv("WATCHDOG_PID");
	char *end;
	unsigned long long v;

	if (!usec)
		return 0;
	if (pid) {
		unsigned long long p = strtoull(pid, &end, 10);
		if (*end || p != (unsigned long long)getpid())
			return 0;
	}
	errno = 0;
	v = strtoull(usec, &end, 10);
	if (errno || *end || end == usec)
		return 0;
	return v;
}
