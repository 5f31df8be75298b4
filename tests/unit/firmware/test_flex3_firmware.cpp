// User-supplied camera firmware: the SHA-256 checksum file must exist, be
// well formed and match before a byte goes to a camera; size limits.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" {
#include "hal/flex3_proto.h"
#include "hal/linux/flex3_firmware.h"
}

namespace {

struct Dir {
	std::string path;
	std::vector<std::string> files;
	Dir()
	{
		char t[] = "/tmp/doppel_fw_XXXXXX";
		path = mkdtemp(t) ? t : "";
	}
	std::string write(const std::string &name, const std::string &bytes)
	{
		std::string p = path + "/" + name;
		std::ofstream(p, std::ios::binary) << bytes;
		files.push_back(p);
		return p;
	}
	~Dir()
	{
		for (auto &f : files)
			unlink(f.c_str());
		rmdir(path.c_str());
	}
};

// A well-formed SHA-256 that is not the test file's.
const char *kBody = "doppel test firmware\n";
const char *kSha = "1f3e1e1ad3aa70cb9f09b3ab8e5f8d6ea2b3b0c5c7f9e5a4a6d5f8b3c7e9d1a2";

TEST(Flex3Firmware, ChecksumFileRules)
{
	Dir d;
	ASSERT_FALSE(d.path.empty());
	std::string fw = d.write("cam.fw", kBody);
	flex3_firmware f;
	char err[512];

	// No checksum file: refused, and the message says how to make one.
	EXPECT_EQ(flex3_firmware_load(&f, fw.c_str(), err, sizeof(err)), -ENOENT);
	EXPECT_NE(std::strstr(err, "sha256sum"), nullptr) << err;

	// Compute the real digest with the system's sha256sum (independent of
	// libsodium), then check good, bad and malformed checksum files.
	std::string cmd = "sha256sum '" + fw + "' > '" + fw + ".sha256'";
	ASSERT_EQ(std::system(cmd.c_str()), 0);
	d.files.push_back(fw + ".sha256");
	ASSERT_EQ(flex3_firmware_load(&f, fw.c_str(), err, sizeof(err)), 0) << err;
	EXPECT_EQ(f.size, std::strlen(kBody));
	EXPECT_EQ(f.checksum, flex3_fw_checksum((const uint8_t *)kBody, std::strlen(kBody)));
	flex3_firmware_free(&f);

	d.write("cam.fw.sha256", std::string(kSha) + "  cam.fw\n");
	EXPECT_EQ(flex3_firmware_load(&f, fw.c_str(), err, sizeof(err)), -EKEYREJECTED);
	EXPECT_NE(std::strstr(err, "does not match"), nullptr) << err;
	EXPECT_EQ(f.data, nullptr);

	d.write("cam.fw.sha256", "abc  cam.fw\n");
	EXPECT_EQ(flex3_firmware_load(&f, fw.c_str(), err, sizeof(err)), -EBADMSG);
	EXPECT_NE(std::strstr(err, "64 hex digits"), nullptr) << err;
	d.write("cam.fw.sha256", std::string(kSha) + "0 cam.fw\n"); // 65 digits
	EXPECT_EQ(flex3_firmware_load(&f, fw.c_str(), err, sizeof(err)), -EBADMSG);
}

TEST(Flex3Firmware, SizeLimits)
{
	Dir d;
	ASSERT_FALSE(d.path.empty());
	flex3_firmware f;
	char err[512];
	std::string empty = d.write("empty.fw", "");
	ASSERT_EQ(std::system(("sha256sum '" + empty + "' > '" + empty + ".sha256'").c_str()), 0);
	d.files.push_back(empty + ".sha256");
	EXPECT_EQ(flex3_firmware_load(&f, empty.c_str(), err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::strstr(err, "empty"), nullptr) << err;

	std::string big = d.write("big.fw", std::string(FLEX3_FIRMWARE_MAX + 1, 'x'));
	d.write("big.fw.sha256", std::string(64, '0') + "  big.fw\n");
	EXPECT_EQ(flex3_firmware_load(&f, big.c_str(), err, sizeof(err)), -EFBIG);
	EXPECT_NE(std::strstr(err, "larger than"), nullptr) << err;
}

} // namespace
