/* flex3_firmware.h - loading the camera firmware the user supplies for the
 * flex3 backend. Doppel ships no firmware.
 *
 * The file (raw bytes as uploaded; decompress linuxtrack's .fw.gz first)
 * must have a checksum file beside it, PATH.sha256, in sha256sum(1) format
 * ("<64 hex digits>  <name>"). The SHA-256 of the file must match before
 * anything is sent to a camera; after the upload the camera's own 16-bit
 * checksum (flex3_fw_checksum()) must match too (cam_flex3.c checks it).
 */
#ifndef DOPPEL_HAL_LINUX_FLEX3_FIRMWARE_H
#define DOPPEL_HAL_LINUX_FLEX3_FIRMWARE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FLEX3_FIRMWARE_MAX (4u << 20) /* bytes; larger files are refused */

struct flex3_firmware {
	uint8_t *data; /* owned: flex3_firmware_free() */
	size_t size;
	uint16_t checksum; /* flex3_fw_checksum() of data */
	char sha256_hex[65];
};

/* Reads and verifies path. 0, or -ENOENT/-EACCES (file or checksum file),
 * -EFBIG (over FLEX3_FIRMWARE_MAX or empty: -EINVAL), -EBADMSG (checksum
 * file malformed), -EKEYREJECTED (SHA-256 mismatch); err names the file and
 * the problem. */
int flex3_firmware_load(struct flex3_firmware *fw, const char *path, char *err, size_t errlen);
void flex3_firmware_free(struct flex3_firmware *fw);

#ifdef __cplusplus
}
#endif
#endif
