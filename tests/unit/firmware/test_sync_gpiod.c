/* The gpiod sync backend. Always: configuration errors are one-line and
 * nothing is opened. With a GPIO chip: set DOPPEL_GPIO_CHIP and
 * DOPPEL_GPIO_SYNC_LINE (an unused output line; DOPPEL_GPIO_STROBE_LINE
 * optional) and the master runs 0.5 s at 100 fps: consecutive ids, mean
 * period within 0.5 %, every interval within 1 ms of 10 ms. Skips (77)
 * where /dev/gpiochip* is missing or the lines are not given (driving a
 * guessed line could switch real hardware). */
#define _GNU_SOURCE
#include <errno.h>
#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../common/check.h"
#include "hal/sync.h"

extern const struct sync_ops sync_gpiod_ops;

static void config(struct sync_config *c)
{
	memset(c, 0, sizeof(*c));
	c->role = SYNC_MASTER;
	c->fps = 100;
	c->exposure_us = 2000;
	c->strobe_lead_us = 100;
	c->sync_line = 0;
	c->strobe_line = -1;
	snprintf(c->chip, sizeof(c->chip), "gpiochip0");
}

int main(void)
{
	struct sync_config c;
	struct sync_dev *dev = NULL;
	char err[256];
	glob_t gl;
	const char *chip = getenv("DOPPEL_GPIO_CHIP"), *line = getenv("DOPPEL_GPIO_SYNC_LINE");
	int have_chips;

	check_case = "no such chip";
	config(&c);
	snprintf(c.chip, sizeof(c.chip), "doppel-no-such-chip");
	err[0] = '\0';
	CHECK(sync_gpiod_ops.create(&dev, &c, err, sizeof(err)) < 0);
	CHECK(strstr(err, "doppel-no-such-chip") != NULL);
	CHECK(dev == NULL);
	check_case = "exposure longer than a frame";
	config(&c);
	c.exposure_us = 9950;
	CHECK_EQ_INT(sync_gpiod_ops.create(&dev, &c, err, sizeof(err)), -EINVAL);
	CHECK(strstr(err, "exposure 9950 us") != NULL);
	check_case = "strobe on the sync line";
	config(&c);
	c.strobe_line = 0;
	CHECK_EQ_INT(sync_gpiod_ops.create(&dev, &c, err, sizeof(err)), -EINVAL);
	CHECK(strstr(err, "different strobe line") != NULL);
	check_case = "slave fps";
	config(&c);
	c.role = SYNC_SLAVE;
	c.fps = 0;
	CHECK_EQ_INT(sync_gpiod_ops.create(&dev, &c, err, sizeof(err)), -EINVAL);
	if (check_failures)
		return check_exit("firmware_sync_gpiod_test");

	have_chips = glob("/dev/gpiochip*", 0, NULL, &gl) == 0;
	if (have_chips)
		globfree(&gl);
	if (!have_chips) {
		printf("SKIP: no /dev/gpiochip* (configuration checks passed: %d)\n", check_count);
		return 77;
	}
	if (!chip || !line) {
		printf("SKIP: set DOPPEL_GPIO_CHIP and DOPPEL_GPIO_SYNC_LINE to an unused line to "
		       "run the master on real hardware\n");
		return 77;
	}
	config(&c);
	snprintf(c.chip, sizeof(c.chip), "%s", chip);
	c.sync_line = atoi(line);
	c.strobe_line = getenv("DOPPEL_GPIO_STROBE_LINE") ? atoi(getenv("DOPPEL_GPIO_STROBE_LINE")) : -1;
	check_case = "master on hardware";
	if (sync_gpiod_ops.create(&dev, &c, err, sizeof(err))) {
		fprintf(stderr, "%s\n", err);
		CHECK(0);
		return check_exit("firmware_sync_gpiod_test");
	}
	CHECK_EQ_INT(sync_gpiod_ops.start(dev), 0);
	{
		struct sync_event ev[64], all[128];
		size_t n = 0;
		struct timespec end, now;
		clock_gettime(CLOCK_MONOTONIC, &end);
		end.tv_nsec += 500000000;
		if (end.tv_nsec >= 1000000000) {
			end.tv_sec++;
			end.tv_nsec -= 1000000000;
		}
		do {
			int k = sync_gpiod_ops.read(dev, ev, 64);
			CHECK(k >= 0);
			for (int i = 0; i < k && n < 128; i++)
				all[n++] = ev[i];
			struct timespec d = {0, 2000000};
			nanosleep(&d, NULL);
			clock_gettime(CLOCK_MONOTONIC, &now);
		} while (now.tv_sec < end.tv_sec || (now.tv_sec == end.tv_sec && now.tv_nsec < end.tv_nsec));
		CHECK_EQ_INT(sync_gpiod_ops.stop(dev), 0);
		CHECK(n >= 45 && n <= 50);
		for (size_t i = 1; i < n; i++) {
			long long dt = (long long)(all[i].t_ns - all[i - 1].t_ns);
			CHECK_EQ_INT(all[i].sync_id, all[i - 1].sync_id + 1);
			CHECK(dt > 9000000 && dt < 11000000);
		}
		if (n >= 2) {
			double mean = (double)(all[n - 1].t_ns - all[0].t_ns) / (double)(n - 1);
			printf("master: %zu pulses, mean period %.1f us\n", n, mean / 1000);
			CHECK(mean > 9950000 && mean < 10050000);
		}
	}
	sync_gpiod_ops.destroy(dev);
	return check_exit("firmware_sync_gpiod_test");
}
