/* cam_flex3.c - NaturalPoint (USB vendor 0x131d) cameras over libusb
 * (cam_flex3_ops, name "flex3").
 *
 * EXPERIMENTAL, UNVERIFIED ON FLEX3 HARDWARE: the protocol is the public
 * TrackIR-family one (hal/flex3_proto.h); nobody has run this against a
 * FLEX3 yet.
 *
 * One backend instance drives every 0x131d camera. cam_config.count
 * cameras are expected (0 = those present at create()), numbered by USB
 * port path in ascending order, so the numbering stays put while the
 * cabling does. A libusb event thread handles the asynchronous bulk-in
 * transfers (FLEX3_TRANSFERS in flight per camera, FLEX3_XFER_SIZE bytes
 * each), decodes them (flex3_decoder) and queues finished frames;
 * dispatch() hands them to the core in its thread, and an eventfd is the
 * poll_fd. Hotplug: a camera that leaves is marked disconnected (its
 * transfers cancelled); one that arrives takes the slot with its serial,
 * else the first free slot, and is initialised again.
 *
 * Frames carry stripes. The sync id of a frame is the camera's frame count
 * since start() (all cameras are triggered by the same sync line, so the
 * counts agree; the core's assembler checks the times), t_available_ns is
 * when its last transfer completed and t_exposure_ns is that minus half
 * the exposure (USB latency unknown until measured on hardware).
 *
 * cam_config.source: the camera firmware file (see flex3_firmware.h), or
 * empty when the cameras keep their firmware. Nothing is uploaded unless
 * the camera reports a different checksum.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <libusb.h>
#include <poll.h>
#include <stdarg.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "hal/cam.h"
#include "hal/flex3_proto.h"
#include "hal/linux/flex3_firmware.h"

#define FLEX3_TRANSFERS 4
#define FLEX3_XFER_SIZE 16384
#define FLEX3_MAX_STRIPES 4096
#define FLEX3_QUEUE 8           /* finished frames waiting for dispatch(), per camera */
#define FLEX3_CMD_TIMEOUT_MS 500
#define FLEX3_PORT_MAX 8

struct flex3_backend;

struct queued_frame {
	uint32_t sync_id;
	uint64_t t_available_ns;
	size_t n;
	struct blob_stripe s[FLEX3_MAX_STRIPES];
};

struct flex3_cam {
	struct flex3_backend *b;
	int index;
	libusb_device *dev;   /* referenced while in the slot */
	libusb_device_handle *h;
	uint8_t ports[FLEX3_PORT_MAX];
	int nports;
	uint8_t bus;
	const struct flex3_model *model;
	uint8_t ep_in, ep_out;
	char serial[CAM_SERIAL_MAX];
	struct flex3_decoder dec;
	struct blob_stripe dec_buf[FLEX3_MAX_STRIPES];
	struct libusb_transfer *xfer[FLEX3_TRANSFERS];
	uint8_t *xbuf[FLEX3_TRANSFERS];
	atomic_int in_flight;
	atomic_int streaming;
	/* filled by the decoder's callbacks during initialisation */
	struct flex3_status status;
	int have_status;
	struct flex3_info info;
	int have_info;
	/* frames for dispatch(), guarded by b->lock */
	struct queued_frame *q;
	size_t q_head, q_count;
	uint32_t frame_count;
	struct cam_health health;
};

struct flex3_backend {
	struct cam_dev dev;
	struct cam_config cfg;
	libusb_context *ctx;
	libusb_hotplug_callback_handle hotplug;
	int have_hotplug;
	pthread_t thread;
	atomic_int running;
	int started;
	pthread_mutex_t lock;
	int efd;
	struct flex3_firmware fw;
	int have_fw;
	int count;
	struct flex3_cam cams[CAM_MAX_CAMERAS];
	/* hotplug events, handled in the event thread outside the callback */
	libusb_device *arrived[CAM_MAX_CAMERAS * 2];
	int narrived;
	libusb_device *left[CAM_MAX_CAMERAS * 2];
	int nleft;
};

const struct cam_ops cam_flex3_ops;

#define to_b(d) ((struct flex3_backend *)((char *)(d) - offsetof(struct flex3_backend, dev)))

static uint64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static void logf_(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void logf_(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("flex3: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
}

/* ---- decoder callbacks ------------------------------------------------ */

static void on_frame(void *user, const struct blob_stripe *s, size_t n, uint32_t frame_no)
{
	struct flex3_cam *c = user;
	struct flex3_backend *b = c->b;
	struct queued_frame *q;
	uint64_t one = 1;

	(void)frame_no;
	if (!c->streaming)
		return; /* frames during initialisation are stale */
	pthread_mutex_lock(&b->lock);
	c->frame_count++;
	if (c->q_count == FLEX3_QUEUE) {
		/* The core is behind: drop this frame. (Not the oldest: that
		 * slot may be the one dispatch() is delivering right now.) */
		c->health.dropped++;
		pthread_mutex_unlock(&b->lock);
		return;
	}
	q = &c->q[(c->q_head + c->q_count) % FLEX3_QUEUE];
	q->sync_id = c->frame_count - 1;
	q->t_available_ns = mono_ns();
	q->n = n;
	memcpy(q->s, s, n * sizeof(*s));
	c->q_count++;
	pthread_mutex_unlock(&b->lock);
	if (write(b->efd, &one, sizeof(one)) < 0) {
		/* saturated eventfd: still readable */
	}
}

static void on_status(void *user, const struct flex3_status *st)
{
	struct flex3_cam *c = user;
	c->status = *st;
	c->have_status = 1;
}

static void on_info(void *user, const struct flex3_info *info)
{
	struct flex3_cam *c = user;
	c->info = *info;
	c->have_info = 1;
}

/* ---- synchronous commands (initialisation, set()) ---------------------- */

static int usb_err(int rc)
{
	switch (rc) {
	case LIBUSB_ERROR_IO: return -EIO;
	case LIBUSB_ERROR_INVALID_PARAM: return -EINVAL;
	case LIBUSB_ERROR_ACCESS: return -EACCES;
	case LIBUSB_ERROR_NO_DEVICE: return -ENODEV;
	case LIBUSB_ERROR_NOT_FOUND: return -ENOENT;
	case LIBUSB_ERROR_BUSY: return -EBUSY;
	case LIBUSB_ERROR_TIMEOUT: return -ETIMEDOUT;
	case LIBUSB_ERROR_OVERFLOW: return -EOVERFLOW;
	case LIBUSB_ERROR_PIPE: return -EPIPE;
	case LIBUSB_ERROR_NO_MEM: return -ENOMEM;
	case LIBUSB_ERROR_NOT_SUPPORTED: return -EOPNOTSUPP;
	default: return -EIO;
	}
}

static int send_cmd(struct flex3_cam *c, const uint8_t *msg, int len)
{
	int done = 0, rc;

	if (len < 0)
		return len;
	rc = libusb_bulk_transfer(c->h, c->ep_out, (unsigned char *)msg, len, &done,
				  FLEX3_CMD_TIMEOUT_MS);
	if (rc)
		return usb_err(rc);
	return done == len ? 0 : -EIO;
}

/* Reads bulk-in synchronously for up to ms, feeding the decoder, until
 * *flag is set (or, with flag NULL, until a read times out: a drain). */
static int read_until(struct flex3_cam *c, int *flag, int ms)
{
	uint8_t buf[FLEX3_XFER_SIZE];
	uint64_t end = mono_ns() + (uint64_t)ms * 1000000ull;

	while (mono_ns() < end) {
		int got = 0, rc = libusb_bulk_transfer(c->h, c->ep_in, buf, sizeof(buf), &got, 100);
		if (rc == LIBUSB_ERROR_TIMEOUT) {
			if (!flag)
				return 0;
			continue;
		}
		if (rc)
			return usb_err(rc);
		if (flex3_decoder_feed(&c->dec, buf, (size_t)got) < 0)
			logf_("cam%d: during setup: %s", c->index, flex3_decoder_error(&c->dec));
		if (flag && *flag)
			return 0;
	}
	return flag ? -ETIMEDOUT : 0;
}

static int request(struct flex3_cam *c, enum flex3_op op, int *flag)
{
	uint8_t msg[4];
	int rc;

	*flag = 0;
	rc = send_cmd(c, msg, flex3_cmd_simple(msg, sizeof(msg), op));
	if (rc)
		return rc;
	return read_until(c, flag, 1000);
}

static int upload_firmware(struct flex3_cam *c, const struct flex3_firmware *fw)
{
	uint8_t msg[FLEX3_FW_CHUNK + 2];
	int rc = send_cmd(c, msg, flex3_cmd_simple(msg, sizeof(msg), FLEX3_OP_FPGA_INIT));

	for (size_t off = 0; !rc && off < fw->size; off += FLEX3_FW_CHUNK) {
		size_t n = fw->size - off < FLEX3_FW_CHUNK ? fw->size - off : FLEX3_FW_CHUNK;
		rc = send_cmd(c, msg, flex3_cmd_fw_data(msg, sizeof(msg), fw->data + off, n));
	}
	return rc;
}

/* Brings one opened camera from any state to streaming-ready. */
static int init_camera(struct flex3_cam *c)
{
	struct flex3_backend *b = c->b;
	uint8_t msg[8];
	int rc;

	struct flex3_callbacks cb = {on_frame, on_status, on_info, c};
	flex3_decoder_init(&c->dec, c->model, c->dec_buf, FLEX3_MAX_STRIPES, &cb);
	c->streaming = 0;
	if ((rc = send_cmd(c, msg, flex3_cmd_video(msg, sizeof(msg), 0))) ||
	    (rc = send_cmd(c, msg, flex3_cmd_simple(msg, sizeof(msg), FLEX3_OP_STOP))) ||
	    (rc = send_cmd(c, msg, flex3_cmd_simple(msg, sizeof(msg), FLEX3_OP_FIFO_FLUSH))))
		return rc;
	read_until(c, NULL, 300);
	rc = request(c, FLEX3_OP_GET_CONF, &c->have_info);
	if (rc) {
		logf_("cam%d: no device-info reply: %s", c->index, strerror(-rc));
		return rc;
	}
	snprintf(c->serial, sizeof(c->serial), "%s-%u", c->model->product_id ? "TIR" : "FLEX3",
		 (unsigned)c->info.serial);
	rc = request(c, FLEX3_OP_GET_STATUS, &c->have_status);
	if (rc) {
		logf_("cam%d: no status reply: %s", c->index, strerror(-rc));
		return rc;
	}
	if (b->have_fw && (!c->status.fw_loaded || c->status.fw_checksum != b->fw.checksum)) {
		logf_("cam%d: uploading firmware (%zu bytes, checksum 0x%04x; camera has %s0x%04x)",
		      c->index, b->fw.size, b->fw.checksum, c->status.fw_loaded ? "" : "none, ",
		      c->status.fw_checksum);
		rc = upload_firmware(c, &b->fw);
		if (!rc)
			rc = request(c, FLEX3_OP_GET_STATUS, &c->have_status);
		if (rc)
			return rc;
	}
	if (b->have_fw && c->status.fw_checksum != b->fw.checksum) {
		logf_("cam%d: firmware checksum 0x%04x after upload, file has 0x%04x", c->index,
		      c->status.fw_checksum, b->fw.checksum);
		return -EKEYREJECTED;
	}
	if (!b->have_fw && !c->status.fw_loaded) {
		logf_("cam%d: camera has no firmware loaded; give the firmware file as cam.source",
		      c->index);
		return -ENOEXEC;
	}
	for (int tries = 0; c->status.cfg_flag == 1 && tries < 20; tries++) {
		if ((rc = send_cmd(c, msg, flex3_cmd_simple(msg, sizeof(msg), FLEX3_OP_CFG_RELOAD))) ||
		    (rc = request(c, FLEX3_OP_GET_STATUS, &c->have_status)))
			return rc;
	}
	if (c->status.cfg_flag != 2)
		logf_("cam%d: configuration flag %u (2 expected); continuing", c->index,
		      (unsigned)c->status.cfg_flag);
	rc = flex3_cmd_threshold(msg, sizeof(msg), c->model, b->cfg.threshold);
	if (rc == -ERANGE) {
		logf_("cam%d: threshold %d outside %d..%d for %s", c->index, b->cfg.threshold,
		      c->model->threshold_min, c->model->threshold_max, c->model->name);
		return -EINVAL;
	}
	if ((rc = send_cmd(c, msg, rc)) ||
	    (rc = send_cmd(c, msg, flex3_cmd_led(msg, sizeof(msg), FLEX3_LED_IR, FLEX3_LED_IR))))
		return rc;
	flex3_decoder_reset(&c->dec);
	return 0;
}

/* ---- asynchronous streaming ---------------------------------------------- */

static void LIBUSB_CALL xfer_done(struct libusb_transfer *t)
{
	struct flex3_cam *c = t->user_data;

	atomic_fetch_sub(&c->in_flight, 1);
	if (t->status == LIBUSB_TRANSFER_COMPLETED) {
		if (flex3_decoder_feed(&c->dec, t->buffer, (size_t)t->actual_length) < 0) {
			uint32_t errors;
			pthread_mutex_lock(&c->b->lock);
			errors = ++c->health.errors;
			pthread_mutex_unlock(&c->b->lock);
			/* rate-limited: the first 10, then every 1000th */
			if (errors <= 10 || errors % 1000 == 0)
				logf_("cam%d: %s (%u errors)", c->index, flex3_decoder_error(&c->dec),
				      (unsigned)errors);
		}
	} else if (t->status == LIBUSB_TRANSFER_CANCELLED) {
		return;
	} else if (t->status == LIBUSB_TRANSFER_NO_DEVICE) {
		atomic_store(&c->streaming, 0);
		return;
	} else {
		pthread_mutex_lock(&c->b->lock);
		c->health.errors++;
		c->health.dropped++;
		pthread_mutex_unlock(&c->b->lock);
		flex3_decoder_reset(&c->dec);
	}
	if (atomic_load(&c->streaming) && libusb_submit_transfer(t) == 0)
		atomic_fetch_add(&c->in_flight, 1);
}

static int start_streaming(struct flex3_cam *c)
{
	uint8_t msg[4];
	int rc;

	c->streaming = 1;
	for (int i = 0; i < FLEX3_TRANSFERS; i++) {
		libusb_fill_bulk_transfer(c->xfer[i], c->h, c->ep_in, c->xbuf[i], FLEX3_XFER_SIZE,
					  xfer_done, c, 0);
		rc = libusb_submit_transfer(c->xfer[i]);
		if (rc) {
			c->streaming = 0;
			return usb_err(rc);
		}
		atomic_fetch_add(&c->in_flight, 1);
	}
	return send_cmd(c, msg, flex3_cmd_video(msg, sizeof(msg), 1));
}

static void stop_streaming(struct flex3_cam *c)
{
	uint8_t msg[4];

	if (!c->h)
		return;
	if (c->streaming)
		send_cmd(c, msg, flex3_cmd_video(msg, sizeof(msg), 0));
	c->streaming = 0;
	for (int i = 0; i < FLEX3_TRANSFERS; i++)
		libusb_cancel_transfer(c->xfer[i]);
}

/* ---- device slots --------------------------------------------------------- */

static int find_endpoints(libusb_device *dev, uint8_t *in, uint8_t *out)
{
	struct libusb_config_descriptor *cd;
	int rc = libusb_get_active_config_descriptor(dev, &cd);

	*in = *out = 0;
	if (rc)
		rc = libusb_get_config_descriptor(dev, 0, &cd);
	if (rc)
		return usb_err(rc);
	if (cd->bNumInterfaces > 0 && cd->interface[0].num_altsetting > 0) {
		const struct libusb_interface_descriptor *id = &cd->interface[0].altsetting[0];
		for (int i = 0; i < id->bNumEndpoints; i++) {
			const struct libusb_endpoint_descriptor *ep = &id->endpoint[i];
			if ((ep->bmAttributes & LIBUSB_TRANSFER_TYPE_MASK) != LIBUSB_TRANSFER_TYPE_BULK)
				continue;
			if ((ep->bEndpointAddress & LIBUSB_ENDPOINT_DIR_MASK) == LIBUSB_ENDPOINT_IN) {
				if (!*in)
					*in = ep->bEndpointAddress;
			} else if (!*out) {
				*out = ep->bEndpointAddress;
			}
		}
	}
	libusb_free_config_descriptor(cd);
	return (*in && *out) ? 0 : -ENOENT;
}

static void close_slot(struct flex3_cam *c)
{
	if (c->h) {
		stop_streaming(c);
		/* Let the cancellations complete before the handle goes. */
		for (int i = 0; i < 50 && atomic_load(&c->in_flight) > 0; i++) {
			struct timeval tv = {0, 10000};
			libusb_handle_events_timeout_completed(c->b->ctx, &tv, NULL);
		}
		libusb_release_interface(c->h, 0);
		libusb_close(c->h);
		c->h = NULL;
	}
	if (c->dev) {
		libusb_unref_device(c->dev);
		c->dev = NULL;
	}
	c->health.connected = 0;
}

static int open_slot(struct flex3_cam *c, libusb_device *dev)
{
	struct libusb_device_descriptor dd;
	int rc;

	if ((rc = libusb_get_device_descriptor(dev, &dd)))
		return usb_err(rc);
	c->model = flex3_model_find(dd.idProduct);
	if (!c->model) {
		c->model = flex3_model_fallback();
		logf_("cam%d: product 0x%04x unknown, assuming %s", c->index, dd.idProduct,
		      c->model->name);
	}
	if ((rc = find_endpoints(dev, &c->ep_in, &c->ep_out))) {
		logf_("cam%d: 0x131d:0x%04x has no bulk in/out pair on interface 0", c->index,
		      dd.idProduct);
		return rc;
	}
	if ((rc = libusb_open(dev, &c->h))) {
		logf_("cam%d: open: %s%s", c->index, libusb_strerror(rc),
		      rc == LIBUSB_ERROR_ACCESS ? " (install the udev rules: docs/BOOTH.md)" : "");
		c->h = NULL;
		return usb_err(rc);
	}
	libusb_set_auto_detach_kernel_driver(c->h, 1);
	if ((rc = libusb_claim_interface(c->h, 0))) {
		logf_("cam%d: claim interface: %s", c->index, libusb_strerror(rc));
		libusb_close(c->h);
		c->h = NULL;
		return usb_err(rc);
	}
	c->dev = libusb_ref_device(dev);
	c->bus = libusb_get_bus_number(dev);
	c->nports = libusb_get_port_numbers(dev, c->ports, FLEX3_PORT_MAX);
	rc = init_camera(c);
	if (rc) {
		close_slot(c);
		return rc;
	}
	c->health.connected = 1;
	return 0;
}

static int same_port(const struct flex3_cam *c, libusb_device *dev)
{
	uint8_t p[FLEX3_PORT_MAX];
	int n = libusb_get_port_numbers(dev, p, FLEX3_PORT_MAX);
	return n == c->nports && libusb_get_bus_number(dev) == c->bus &&
	       memcmp(p, c->ports, (size_t)n) == 0;
}

static int is_ours(libusb_device *dev)
{
	struct libusb_device_descriptor dd;
	return libusb_get_device_descriptor(dev, &dd) == 0 && dd.idVendor == FLEX3_VENDOR_ID;
}

static int LIBUSB_CALL hotplug_cb(libusb_context *ctx, libusb_device *dev,
				  libusb_hotplug_event ev, void *user)
{
	struct flex3_backend *b = user;
	(void)ctx;
	/* Only note it: opening and initialising uses synchronous transfers,
	 * which a hotplug callback must not. */
	if (ev == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED &&
	    b->narrived < (int)(sizeof(b->arrived) / sizeof(b->arrived[0])))
		b->arrived[b->narrived++] = libusb_ref_device(dev);
	else if (ev == LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT &&
		 b->nleft < (int)(sizeof(b->left) / sizeof(b->left[0])))
		b->left[b->nleft++] = libusb_ref_device(dev);
	return 0;
}

static void handle_hotplug(struct flex3_backend *b)
{
	for (int i = 0; i < b->nleft; i++) {
		for (int k = 0; k < b->count; k++)
			if (b->cams[k].dev == b->left[i]) {
				logf_("cam%d: disconnected", k);
				close_slot(&b->cams[k]);
			}
		libusb_unref_device(b->left[i]);
	}
	b->nleft = 0;
	for (int i = 0; i < b->narrived; i++) {
		libusb_device *dev = b->arrived[i];
		int slot = -1;
		for (int k = 0; k < b->count && slot < 0; k++)
			if (!b->cams[k].h && b->cams[k].nports && same_port(&b->cams[k], dev))
				slot = k;
		for (int k = 0; k < b->count && slot < 0; k++)
			if (!b->cams[k].h)
				slot = k;
		if (slot >= 0) {
			struct flex3_cam *c = &b->cams[slot];
			int rc = open_slot(c, dev);
			if (rc == 0 && b->started)
				rc = start_streaming(c);
			logf_("cam%d: connected (%s)%s%s", slot, c->model ? c->model->name : "?",
			      rc ? ": " : "", rc ? strerror(-rc) : "");
		}
		libusb_unref_device(dev);
	}
	b->narrived = 0;
}

static void *event_thread(void *arg)
{
	struct flex3_backend *b = arg;

	while (atomic_load(&b->running)) {
		struct timeval tv = {0, 100000};
		libusb_handle_events_timeout_completed(b->ctx, &tv, NULL);
		if (b->narrived || b->nleft)
			handle_hotplug(b);
	}
	return NULL;
}

/* ---- ops ------------------------------------------------------------------ */

static int cmp_ports(const void *a, const void *b)
{
	libusb_device *const *x = a, *const *y = b;
	uint8_t px[FLEX3_PORT_MAX], py[FLEX3_PORT_MAX];
	int nx = libusb_get_port_numbers(*x, px, FLEX3_PORT_MAX);
	int ny = libusb_get_port_numbers(*y, py, FLEX3_PORT_MAX);
	int bx = libusb_get_bus_number(*x), by = libusb_get_bus_number(*y);
	if (bx != by)
		return bx - by;
	for (int i = 0; i < nx && i < ny; i++)
		if (px[i] != py[i])
			return px[i] - py[i];
	return nx - ny;
}

static void flex3_destroy(struct cam_dev *dev);

static int flex3_create(struct cam_dev **out, const struct cam_config *cfg, char *err,
			size_t errlen)
{
	struct flex3_backend *b;
	libusb_device **list = NULL, *found[CAM_MAX_CAMERAS];
	ssize_t n;
	int nfound = 0, rc;

	if (cfg->count < 0 || cfg->count > CAM_MAX_CAMERAS) {
		snprintf(err, errlen, "flex3: %d cameras (0..%d)", cfg->count, CAM_MAX_CAMERAS);
		return -EINVAL;
	}
	b = calloc(1, sizeof(*b));
	if (!b)
		return -ENOMEM;
	b->cfg = *cfg;
	b->dev.ops = &cam_flex3_ops;
	b->efd = -1;
	pthread_mutex_init(&b->lock, NULL);
	if (cfg->source[0]) {
		rc = flex3_firmware_load(&b->fw, cfg->source, err, errlen);
		if (rc)
			goto err_destroy;
		b->have_fw = 1;
	}
	rc = libusb_init(&b->ctx);
	if (rc) {
		snprintf(err, errlen, "flex3: libusb: %s", libusb_strerror(rc));
		b->ctx = NULL;
		rc = usb_err(rc);
		goto err_destroy;
	}
	b->efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (b->efd < 0) {
		rc = -errno;
		goto err_destroy;
	}
	n = libusb_get_device_list(b->ctx, &list);
	for (ssize_t i = 0; i < n && nfound < CAM_MAX_CAMERAS; i++)
		if (is_ours(list[i]))
			found[nfound++] = list[i];
	qsort(found, (size_t)nfound, sizeof(found[0]), cmp_ports);
	b->count = cfg->count ? cfg->count : nfound;
	if (b->count == 0) {
		snprintf(err, errlen, "flex3: no NaturalPoint (USB 0x131d) camera found");
		rc = -ENODEV;
		goto err_free_list;
	}
	for (int k = 0; k < b->count; k++) {
		struct flex3_cam *c = &b->cams[k];
		c->b = b;
		c->index = k;
		c->q = calloc(FLEX3_QUEUE, sizeof(*c->q));
		if (!c->q) {
			rc = -ENOMEM;
			goto err_free_list;
		}
		for (int i = 0; i < FLEX3_TRANSFERS; i++) {
			c->xfer[i] = libusb_alloc_transfer(0);
			c->xbuf[i] = malloc(FLEX3_XFER_SIZE);
			if (!c->xfer[i] || !c->xbuf[i]) {
				rc = -ENOMEM;
				goto err_free_list;
			}
		}
	}
	for (int k = 0; k < b->count && k < nfound; k++) {
		rc = open_slot(&b->cams[k], found[k]);
		if (rc) {
			snprintf(err, errlen, "flex3: camera %d (USB bus %d): %s (details above)", k,
				 libusb_get_bus_number(found[k]), strerror(-rc));
			goto err_free_list;
		}
	}
	if (nfound < b->count)
		logf_("%d of %d cameras present; the others are taken when plugged in", nfound,
		      b->count);
	libusb_free_device_list(list, 1);
	list = NULL;
	if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) {
		rc = libusb_hotplug_register_callback(
			b->ctx, LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT,
			0, FLEX3_VENDOR_ID, LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
			hotplug_cb, b, &b->hotplug);
		b->have_hotplug = rc == 0;
	}
	if (!b->have_hotplug)
		logf_("libusb without hotplug: a camera that leaves stays away until restart");
	atomic_store(&b->running, 1);
	rc = -pthread_create(&b->thread, NULL, event_thread, b);
	if (rc) {
		atomic_store(&b->running, 0);
		goto err_destroy;
	}
	*out = &b->dev;
	return 0;

err_free_list:
	if (list)
		libusb_free_device_list(list, 1);
err_destroy:
	flex3_destroy(&b->dev);
	return rc;
}

static void flex3_destroy(struct cam_dev *dev)
{
	struct flex3_backend *b = to_b(dev);

	if (atomic_exchange(&b->running, 0))
		pthread_join(b->thread, NULL);
	if (b->have_hotplug)
		libusb_hotplug_deregister_callback(b->ctx, b->hotplug);
	for (int k = 0; k < CAM_MAX_CAMERAS; k++) {
		struct flex3_cam *c = &b->cams[k];
		if (!c->b)
			continue;
		close_slot(c);
		for (int i = 0; i < FLEX3_TRANSFERS; i++) {
			if (c->xfer[i])
				libusb_free_transfer(c->xfer[i]);
			free(c->xbuf[i]);
		}
		free(c->q);
	}
	for (int i = 0; i < b->narrived; i++)
		libusb_unref_device(b->arrived[i]);
	for (int i = 0; i < b->nleft; i++)
		libusb_unref_device(b->left[i]);
	if (b->ctx)
		libusb_exit(b->ctx);
	if (b->efd >= 0)
		close(b->efd);
	if (b->have_fw)
		flex3_firmware_free(&b->fw);
	pthread_mutex_destroy(&b->lock);
	free(b);
}

static int flex3_count(struct cam_dev *dev)
{
	return to_b(dev)->count;
}

static int flex3_info(struct cam_dev *dev, int cam, struct cam_info *out)
{
	struct flex3_backend *b = to_b(dev);
	const struct flex3_cam *c;

	if (cam < 0 || cam >= b->count)
		return -EINVAL;
	c = &b->cams[cam];
	memset(out, 0, sizeof(*out));
	snprintf(out->serial, sizeof(out->serial), "%s", c->serial[0] ? c->serial : "absent");
	out->width = c->model ? c->model->width : flex3_model_fallback()->width;
	out->height = c->model ? c->model->height : flex3_model_fallback()->height;
	out->payload = CAM_PAYLOAD_STRIPES;
	return 0;
}

static int flex3_start(struct cam_dev *dev)
{
	struct flex3_backend *b = to_b(dev);
	int rc = 0;

	for (int k = 0; k < b->count; k++) {
		struct flex3_cam *c = &b->cams[k];
		if (!c->h)
			continue;
		pthread_mutex_lock(&b->lock);
		c->q_count = 0;
		c->frame_count = 0;
		memset(&c->health, 0, sizeof(c->health));
		c->health.connected = 1;
		pthread_mutex_unlock(&b->lock);
		flex3_decoder_reset(&c->dec);
		if (!rc)
			rc = start_streaming(c);
	}
	b->started = rc == 0;
	return rc;
}

static int flex3_stop(struct cam_dev *dev)
{
	struct flex3_backend *b = to_b(dev);

	b->started = 0;
	for (int k = 0; k < b->count; k++)
		stop_streaming(&b->cams[k]);
	return 0;
}

static int flex3_poll_fd(struct cam_dev *dev)
{
	return to_b(dev)->efd;
}

static int flex3_dispatch(struct cam_dev *dev, cam_deliver_fn fn, void *ctx)
{
	struct flex3_backend *b = to_b(dev);
	uint64_t drain;
	int delivered = 0;

	if (read(b->efd, &drain, sizeof(drain)) < 0) {
		/* EAGAIN: nothing signalled; queues may still hold frames */
	}
	for (int k = 0; k < b->count; k++) {
		struct flex3_cam *c = &b->cams[k];
		for (;;) {
			struct cam_frame f;
			struct queued_frame *q;
			int rc;

			pthread_mutex_lock(&b->lock);
			if (!c->q_count) {
				pthread_mutex_unlock(&b->lock);
				break;
			}
			q = &c->q[c->q_head];
			pthread_mutex_unlock(&b->lock);
			/* Safe to read unlocked: the event thread only writes
			 * free slots, and this one stays taken until below. */
			memset(&f, 0, sizeof(f));
			f.cam = k;
			f.sync_id = q->sync_id;
			f.t_available_ns = q->t_available_ns;
			f.t_exposure_ns = q->t_available_ns - (uint64_t)b->cfg.exposure_us * 500ull;
			f.payload = CAM_PAYLOAD_STRIPES;
			f.width = c->model->width;
			f.height = c->model->height;
			f.stripes = q->s;
			f.nstripes = q->n;
			rc = fn(ctx, &f);
			pthread_mutex_lock(&b->lock);
			c->q_head = (c->q_head + 1) % FLEX3_QUEUE;
			c->q_count--;
			c->health.frames++;
			c->health.t_last_frame_ns = f.t_available_ns;
			pthread_mutex_unlock(&b->lock);
			if (rc)
				return rc;
			delivered++;
		}
	}
	return delivered;
}

static int flex3_set(struct cam_dev *dev, int cam, enum cam_param p, int value)
{
	struct flex3_backend *b = to_b(dev);
	int first = cam < 0 ? 0 : cam, last = cam < 0 ? b->count - 1 : cam;

	if (cam >= b->count)
		return -EINVAL;
	switch (p) {
	case CAM_PARAM_THRESHOLD:
	case CAM_PARAM_ILLUMINATION:
		break;
	case CAM_PARAM_PAYLOAD:
		return value == CAM_PAYLOAD_STRIPES ? 0 : -EOPNOTSUPP;
	default:
		/* Exposure: the known sensor-register write (0x23 0x42 ...)
		 * has no known unit; frame rate: the sync line sets it; test
		 * patterns: no public command. */
		return -EOPNOTSUPP;
	}
	for (int k = first; k <= last; k++) {
		struct flex3_cam *c = &b->cams[k];
		uint8_t msg[8];
		int len, rc;

		if (!c->h)
			continue;
		if (p == CAM_PARAM_THRESHOLD)
			len = flex3_cmd_threshold(msg, sizeof(msg), c->model, value);
		else if (value < 0 || value > 100)
			return -EINVAL;
		else /* on/off only: any level above 0 is on */
			len = flex3_cmd_led(msg, sizeof(msg), value ? FLEX3_LED_IR : 0, FLEX3_LED_IR);
		if (len == -ERANGE)
			return -EINVAL;
		rc = send_cmd(c, msg, len);
		if (rc)
			return rc;
	}
	if (p == CAM_PARAM_THRESHOLD)
		b->cfg.threshold = value;
	return 0;
}

static int flex3_health(struct cam_dev *dev, int cam, struct cam_health *out)
{
	struct flex3_backend *b = to_b(dev);

	if (cam < 0 || cam >= b->count)
		return -EINVAL;
	pthread_mutex_lock(&b->lock);
	*out = b->cams[cam].health;
	out->connected = b->cams[cam].h != NULL;
	pthread_mutex_unlock(&b->lock);
	return 0;
}

const struct cam_ops cam_flex3_ops = {
	.name = "flex3",
	.description = "NaturalPoint USB cameras (0x131d), TrackIR-family protocol; "
		       "EXPERIMENTAL, unverified on FLEX3",
	.create = flex3_create,
	.destroy = flex3_destroy,
	.count = flex3_count,
	.info = flex3_info,
	.start = flex3_start,
	.stop = flex3_stop,
	.poll_fd = flex3_poll_fd,
	.dispatch = flex3_dispatch,
	.trigger = NULL,
	.set = flex3_set,
	.health = flex3_health,
};
