/* flex3_firmware.c - user-supplied camera firmware, SHA-256 verified (see
 * flex3_firmware.h). */
#define _GNU_SOURCE
#include "hal/linux/flex3_firmware.h"

#include <ctype.h>
#include <errno.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hal/flex3_proto.h"

static int read_all(const char *path, uint8_t **out, size_t *len, size_t max, char *err,
		    size_t errlen)
{
	FILE *f = fopen(path, "rb");
	uint8_t *buf = NULL;
	size_t n = 0, cap = 0;
	int rc = 0;

	if (!f) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", path, strerror(-rc));
		return rc;
	}
	for (;;) {
		size_t got;
		if (n == cap) {
			size_t ncap = cap ? cap * 2 : 65536;
			uint8_t *nb;
			if (cap >= max + 1) {
				snprintf(err, errlen, "%s: larger than %zu bytes", path, max);
				rc = -EFBIG;
				break;
			}
			if (ncap > max + 1)
				ncap = max + 1;
			nb = realloc(buf, ncap);
			if (!nb) {
				rc = -ENOMEM;
				break;
			}
			buf = nb;
			cap = ncap;
		}
		got = fread(buf + n, 1, cap - n, f);
		n += got;
		if (got == 0) {
			if (ferror(f)) {
				snprintf(err, errlen, "%s: read error", path);
				rc = -EIO;
			}
			break;
		}
	}
	fclose(f);
	if (!rc && n > max) {
		snprintf(err, errlen, "%s: larger than %zu bytes", path, max);
		rc = -EFBIG;
	}
	if (rc) {
		free(buf);
		return rc;
	}
	*out = buf;
	*len = n;
	return 0;
}

int flex3_firmware_load(struct flex3_firmware *fw, const char *path, char *err, size_t errlen)
{
	unsigned char digest[crypto_hash_sha256_BYTES];
	char sum_path[4096], want[65];
	uint8_t *sum = NULL;
	size_t sum_len, i;
	int rc;

	memset(fw, 0, sizeof(*fw));
	if (sodium_init() < 0) {
		snprintf(err, errlen, "flex3 firmware: libsodium failed to initialise");
		return -EIO;
	}
	if ((size_t)snprintf(sum_path, sizeof(sum_path), "%s.sha256", path) >= sizeof(sum_path)) {
		snprintf(err, errlen, "flex3 firmware: path too long");
		return -ENAMETOOLONG;
	}
	rc = read_all(sum_path, &sum, &sum_len, 4096, err, errlen);
	if (rc) {
		if (rc == -ENOENT)
			snprintf(err, errlen,
				 "%s: missing; write it with: sha256sum FILE > FILE.sha256 (after "
				 "checking the file's origin)",
				 sum_path);
		return rc;
	}
	for (i = 0; i < 64 && i < sum_len && isxdigit(sum[i]); i++)
		want[i] = (char)tolower(sum[i]);
	want[i] = '\0';
	if (i != 64 || (sum_len > 64 && !isspace(sum[64]))) {
		snprintf(err, errlen, "%s: expected 64 hex digits of SHA-256 at the start", sum_path);
		free(sum);
		return -EBADMSG;
	}
	free(sum);
	rc = read_all(path, &fw->data, &fw->size, FLEX3_FIRMWARE_MAX, err, errlen);
	if (rc)
		return rc;
	if (fw->size == 0) {
		snprintf(err, errlen, "%s: empty", path);
		flex3_firmware_free(fw);
		return -EINVAL;
	}
	crypto_hash_sha256(digest, fw->data, fw->size);
	sodium_bin2hex(fw->sha256_hex, sizeof(fw->sha256_hex), digest, sizeof(digest));
	if (strcmp(fw->sha256_hex, want) != 0) {
		snprintf(err, errlen, "%s: SHA-256 %.16s... does not match %s (%.16s...)", path,
			 fw->sha256_hex, sum_path, want);
		flex3_firmware_free(fw);
		return -EKEYREJECTED;
	}
	fw->checksum = flex3_fw_checksum(fw->data, fw->size);
	return 0;
}

void flex3_firmware_free(struct flex3_firmware *fw)
{
	free(fw->data);
	fw->data = NULL;
	fw->size = 0;
}
