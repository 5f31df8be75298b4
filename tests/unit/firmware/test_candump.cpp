// candump log format: table of good and bad lines (with the reason each bad
// one must give), format/parse round trips, the file reader's line numbers
// and the atomic writer.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

extern "C" {
#include "hal/candump.h"
}

namespace {

struct Good {
	const char *legend, *line;
	uint64_t t_ns;
	const char *iface;
	uint32_t id;
	uint8_t flags, len;
	uint8_t data[8];
};

const Good good[] = {
	{"standard frame, candump -l", "(1436509052.249713) can0 123#DEADBEEF\n", 1436509052249713000ull,
	 "can0", 0x123, 0, 4, {0xde, 0xad, 0xbe, 0xef}},
	{"no data", "(0.000001) vcan0 7FF#", 1000, "vcan0", 0x7ff, 0, 0, {}},
	{"8 bytes, lower-case hex", "(12.5) booth 201#0102030405060708", 12500000000ull, "booth", 0x201,
	 0, 8, {1, 2, 3, 4, 5, 6, 7, 8}},
	{"extended id", "(1.000000) can1 1FFFFFFF#00", 1000000000ull, "can1", 0x1fffffff,
	 BUS_FRAME_EXTENDED, 1, {0}},
	{"remote request", "(2.000000) can0 200#R", 2000000000ull, "can0", 0x200, BUS_FRAME_RTR, 0, {}},
	{"remote request with length", "(2.000000) can0 200#R2", 2000000000ull, "can0", 0x200,
	 BUS_FRAME_RTR, 2, {}},
	{"nanosecond timestamp, CRLF", "(3.123456789) can0 100#AA\r\n", 3123456789ull, "can0", 0x100, 0,
	 1, {0xaa}},
	{"dotted data (cansend style)", "(4.0) can0 101#11.22.33", 4000000000ull, "can0", 0x101, 0, 3,
	 {0x11, 0x22, 0x33}},
};

struct Bad {
	const char *legend, *line, *reason;
};

const Bad bad[] = {
	{"no parenthesis", "1436509052.249713 can0 123#00", "expected '('"},
	{"no fraction", "(1436509052) can0 123#00", "expected '.'"},
	{"empty fraction", "(1.) can0 123#00", "fraction missing"},
	{"10-digit fraction", "(1.1234567890) can0 123#00", "fraction longer"},
	{"no interface", "(1.0)  123#00", "interface name missing"},
	{"interface too long", "(1.0) abcdefghijklmnopq 123#00", "longer than 16"},
	{"no '#'", "(1.0) can0 123", "expected '#'"},
	{"non-hex id", "(1.0) can0 12G#00", "not hexadecimal"},
	{"4-digit id", "(1.0) can0 0123#00", "3 (standard) or 8 (extended)"},
	{"standard id too large", "(1.0) can0 800#00", "above 0x7ff"},
	{"error frame", "(1.0) can0 20000080#0000000000000000", "error frames"},
	{"CAN FD", "(1.0) can0 123##1DEADBEEF", "CAN FD"},
	{"odd data digits", "(1.0) can0 123#ABC", "odd number"},
	{"non-hex data", "(1.0) can0 123#ZZ", "not hexadecimal"},
	{"9 data bytes", "(1.0) can0 123#000102030405060708", "more than 8"},
	{"trailing text", "(1.0) can0 123#00 extra", "unexpected text"},
	{"negative timestamp", "(-1.0) can0 123#00", "seconds missing"},
};

TEST(Candump, GoodLines)
{
	for (const auto &g : good) {
		SCOPED_TRACE(g.legend);
		candump_record r;
		char err[128] = "";
		ASSERT_EQ(candump_parse(g.line, &r, err, sizeof(err)), 1) << err;
		EXPECT_EQ(r.t_ns, g.t_ns);
		EXPECT_STREQ(r.iface, g.iface);
		EXPECT_EQ(r.frame.id, g.id);
		EXPECT_EQ(r.frame.flags, g.flags);
		ASSERT_EQ(r.frame.dlc, g.len);
		if (!(g.flags & BUS_FRAME_RTR)) {
			EXPECT_EQ(std::memcmp(r.frame.data, g.data, g.len), 0);
		}
		// Format and parse again: the same record (timestamps to the µs).
		char line[CANDUMP_LINE_MAX];
		int n = candump_format(&r, line, sizeof(line));
		ASSERT_GT(n, 0);
		EXPECT_EQ(line[n - 1], '\n');
		candump_record r2;
		ASSERT_EQ(candump_parse(line, &r2, err, sizeof(err)), 1) << line << err;
		EXPECT_EQ(r2.t_ns, r.t_ns / 1000 * 1000);
		EXPECT_EQ(r2.frame.id, r.frame.id);
		EXPECT_EQ(r2.frame.flags, r.frame.flags);
		EXPECT_EQ(r2.frame.dlc, r.frame.dlc);
		EXPECT_EQ(std::memcmp(r2.frame.data, r.frame.data, r.frame.dlc), 0);
	}
}

TEST(Candump, FormatIsCandumpL)
{
	candump_record r{};
	r.t_ns = 1436509052249713123ull;
	std::strcpy(r.iface, "can0");
	r.frame.id = 0x44;
	r.frame.dlc = 5;
	const uint8_t d[] = {0x2a, 0x36, 0x6c, 0x2b, 0xba};
	std::memcpy(r.frame.data, d, 5);
	char line[CANDUMP_LINE_MAX];
	ASSERT_GT(candump_format(&r, line, sizeof(line)), 0);
	EXPECT_STREQ(line, "(1436509052.249713) can0 044#2A366C2BBA\n");
	EXPECT_EQ(candump_format(&r, line, 10), -ENOSPC);
	r.frame.id = 0x800;
	EXPECT_EQ(candump_format(&r, line, sizeof(line)), -EINVAL);
	r.frame.id = 0x44;
	r.iface[0] = '\0';
	EXPECT_EQ(candump_format(&r, line, sizeof(line)), -EINVAL);
}

TEST(Candump, BadLines)
{
	for (const auto &b : bad) {
		SCOPED_TRACE(b.legend);
		candump_record r;
		char err[128] = "";
		EXPECT_EQ(candump_parse(b.line, &r, err, sizeof(err)), -EINVAL);
		EXPECT_NE(std::strstr(err, b.reason), nullptr) << "got: " << err;
		EXPECT_NE(std::strstr(err, "column "), nullptr) << err;
	}
}

TEST(Candump, SkipsBlankAndComments)
{
	candump_record r;
	EXPECT_EQ(candump_parse("", &r, nullptr, 0), 0);
	EXPECT_EQ(candump_parse("   \n", &r, nullptr, 0), 0);
	EXPECT_EQ(candump_parse("# recorded at the booth", &r, nullptr, 0), 0);
}

std::string tmpdir()
{
	char tmpl[] = "/tmp/doppel_candump_XXXXXX";
	const char *d = mkdtemp(tmpl);
	return d ? d : "";
}

TEST(Candump, ReaderNamesFileAndLine)
{
	std::string dir = tmpdir();
	ASSERT_FALSE(dir.empty());
	std::string path = dir + "/log";
	{
		std::ofstream o(path);
		o << "# header\n(1.000000) can0 200#0103\n\n(1.100000) can0 201#4B00\n(1.2) can0 201#4\n";
	}
	candump_reader *rd;
	char err[256];
	ASSERT_EQ(candump_reader_open(&rd, path.c_str(), err, sizeof(err)), 0);
	candump_record r;
	EXPECT_EQ(candump_reader_next(rd, &r, err, sizeof(err)), 1);
	EXPECT_EQ(r.frame.id, 0x200u);
	EXPECT_EQ(candump_reader_next(rd, &r, err, sizeof(err)), 1);
	EXPECT_EQ(r.frame.data[0], 0x4b);
	EXPECT_EQ(candump_reader_next(rd, &r, err, sizeof(err)), -EINVAL);
	EXPECT_EQ(std::string(err).rfind(path + ":5: column", 0), 0u) << err;
	candump_reader_close(rd);

	EXPECT_EQ(candump_reader_open(&rd, (dir + "/missing").c_str(), err, sizeof(err)), -ENOENT);
	EXPECT_NE(std::strstr(err, "missing"), nullptr);

	// A NUL byte and an overlong line are errors, not silently cut lines.
	{
		std::ofstream o(path, std::ios::binary);
		o << "(1.000000) can0 200#0103";
		o.put('\0');
		o << "junk\n";
	}
	ASSERT_EQ(candump_reader_open(&rd, path.c_str(), err, sizeof(err)), 0);
	EXPECT_EQ(candump_reader_next(rd, &r, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::strstr(err, ":1: NUL"), nullptr) << err;
	candump_reader_close(rd);
	{
		std::ofstream o(path);
		o << "(1.000000) can0 200#" << std::string(300, '0') << "\n";
	}
	ASSERT_EQ(candump_reader_open(&rd, path.c_str(), err, sizeof(err)), 0);
	EXPECT_EQ(candump_reader_next(rd, &r, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::strstr(err, "longer than"), nullptr) << err;
	candump_reader_close(rd);
	unlink(path.c_str());
	rmdir(dir.c_str());
}

TEST(Candump, WriterIsAtomic)
{
	std::string dir = tmpdir();
	ASSERT_FALSE(dir.empty());
	std::string path = dir + "/rec.log";
	{
		std::ofstream o(path);
		o << "old\n";
	}
	candump_writer *w;
	char err[256];
	ASSERT_EQ(candump_writer_open(&w, path.c_str(), err, sizeof(err)), 0);
	candump_record r{};
	std::strcpy(r.iface, "can0");
	r.frame.id = 0x101;
	r.frame.dlc = 2;
	for (int i = 0; i < 3; i++) {
		r.t_ns = 1000000000ull * (uint64_t)i;
		ASSERT_EQ(candump_writer_write(w, &r), 0);
	}
	{ // not yet replaced
		std::ifstream in(path);
		std::string s;
		std::getline(in, s);
		EXPECT_EQ(s, "old");
	}
	ASSERT_EQ(candump_writer_close(w, err, sizeof(err)), 0) << err;
	candump_reader *rd;
	ASSERT_EQ(candump_reader_open(&rd, path.c_str(), err, sizeof(err)), 0);
	int n = 0;
	while (candump_reader_next(rd, &r, err, sizeof(err)) == 1)
		n++;
	EXPECT_EQ(n, 3);
	candump_reader_close(rd);

	// An aborted recording leaves the old file and no temporary.
	ASSERT_EQ(candump_writer_open(&w, path.c_str(), err, sizeof(err)), 0);
	candump_writer_abort(w);
	ASSERT_EQ(candump_reader_open(&rd, path.c_str(), err, sizeof(err)), 0);
	n = 0;
	while (candump_reader_next(rd, &r, err, sizeof(err)) == 1)
		n++;
	EXPECT_EQ(n, 3);
	candump_reader_close(rd);
	unlink(path.c_str());
	EXPECT_EQ(rmdir(dir.c_str()), 0) << "a temporary file was left behind";
}

} // namespace
