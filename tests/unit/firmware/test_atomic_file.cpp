// Atomic output files: a commit replaces the target, an abort or a failed
// write leaves it as it was, device nodes are written in place, directories
// are refused before any work.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/atomic_file.h"

namespace fs = std::filesystem;

namespace {

struct TempDir {
	fs::path dir;
	TempDir()
	{
		char tmpl[] = "/tmp/doppel-atomic-XXXXXX";
		dir = mkdtemp(tmpl);
	}
	~TempDir() { fs::remove_all(dir); }
};

std::string slurp(const fs::path &p)
{
	std::ifstream in(p);
	std::stringstream ss;
	ss << in.rdbuf();
	return ss.str();
}

void spit(const fs::path &p, const std::string &s) { std::ofstream(p) << s; }

int entries(const fs::path &dir)
{
	int n = 0;
	for (auto &e : fs::directory_iterator(dir)) {
		(void)e;
		n++;
	}
	return n;
}

} // namespace

TEST(AtomicFile, CommitReplacesTheTargetWithOrdinaryPermissions)
{
	TempDir t;
	fs::path p = t.dir / "out.jsonl";
	spit(p, "old\n");
	atomic_file a;
	char err[4608];
	ASSERT_EQ(atomic_file_open(&a, p.c_str(), 0, err, sizeof(err)), 0) << err;
	fputs("new\n", a.f);
	EXPECT_EQ(slurp(p), "old\n"); // nothing visible until the commit
	ASSERT_EQ(atomic_file_commit(&a, err, sizeof(err)), 0) << err;
	EXPECT_EQ(slurp(p), "new\n");
	EXPECT_EQ(entries(t.dir), 1); // no temporary left behind
	mode_t mask = umask(0);
	umask(mask);
	struct stat st;
	ASSERT_EQ(stat(p.c_str(), &st), 0);
	EXPECT_EQ(st.st_mode & 0777, 0666u & ~mask);
}

TEST(AtomicFile, AbortLeavesTheOldFileAndNoTemporary)
{
	TempDir t;
	fs::path p = t.dir / "rec.bin";
	spit(p, "good recording");
	atomic_file a;
	char err[4608];
	ASSERT_EQ(atomic_file_open(&a, p.c_str(), ATOMIC_FILE_FSYNC, err, sizeof(err)), 0) << err;
	fputs("half a", a.f);
	atomic_file_abort(&a);
	EXPECT_EQ(slurp(p), "good recording");
	EXPECT_EQ(entries(t.dir), 1);
}

TEST(AtomicFile, DeviceNodesAreWrittenInPlaceAndAFullOneFails)
{
	if (access("/dev/full", W_OK) != 0)
		GTEST_SKIP() << "/dev/full is not writable here";
	atomic_file a;
	char err[4608];
	ASSERT_EQ(atomic_file_open(&a, "/dev/full", 0, err, sizeof(err)), 0) << err;
	EXPECT_EQ(a.tmp, nullptr);
	for (int i = 0; i < 10000; i++)
		fputs("a line that cannot be stored\n", a.f);
	EXPECT_NE(atomic_file_commit(&a, err, sizeof(err)), 0);
	EXPECT_NE(std::string(err).find("/dev/full: write error"), std::string::npos) << err;
	struct stat st;
	ASSERT_EQ(stat("/dev/full", &st), 0);
	EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/full was replaced by a plain file";
}

TEST(AtomicFile, DirectoriesAndMissingFoldersAreRefusedAtOpen)
{
	TempDir t;
	atomic_file a;
	char err[4608];
	EXPECT_EQ(atomic_file_open(&a, t.dir.c_str(), 0, err, sizeof(err)), -EISDIR);
	EXPECT_NE(std::string(err).find("is a directory"), std::string::npos) << err;
	fs::path missing = t.dir / "nope" / "out.json";
	EXPECT_EQ(atomic_file_open(&a, missing.c_str(), 0, err, sizeof(err)), -ENOENT);
	EXPECT_NE(std::string(err).find(missing.string()), std::string::npos) << err;
	EXPECT_LT(atomic_file_open(&a, "", 0, err, sizeof(err)), 0);
}

TEST(AtomicFile, DashIsStandardOutputOnlyWhenAllowed)
{
	TempDir t;
	atomic_file a;
	char err[4608];
	ASSERT_EQ(atomic_file_open(&a, "-", ATOMIC_FILE_STDOUT, err, sizeof(err)), 0);
	EXPECT_EQ(a.f, stdout);
	EXPECT_EQ(atomic_file_commit(&a, err, sizeof(err)), 0);
	fs::path cwd = fs::current_path();
	fs::current_path(t.dir);
	ASSERT_EQ(atomic_file_open(&a, "-", 0, err, sizeof(err)), 0) << err;
	fputs("x", a.f);
	EXPECT_EQ(atomic_file_commit(&a, err, sizeof(err)), 0) << err;
	fs::current_path(cwd);
	EXPECT_EQ(slurp(t.dir / "-"), "x");
}
