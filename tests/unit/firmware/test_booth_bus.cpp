// Booth bus: the code's message table against firmware/doppel_booth.dbc
// (parsed here, independently of the code), byte layouts worked out by hand,
// round trips and malformed frames.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "hal/booth_bus.h"
}

namespace {

struct DbcSignal {
	std::string name, unit, receiver;
	int start = 0, length = 0;
	bool little_endian = true, is_signed = false;
	double factor = 0, offset = 0, min = 0, max = 0;
	std::map<unsigned, std::string> values;
};

struct DbcMessage {
	unsigned id = 0;
	std::string name, sender;
	int dlc = 0;
	std::vector<DbcSignal> signals;
};

// A DBC subset parser: BO_, SG_ and VAL_ lines, as the Vector format
// defines them. Anything it cannot read fails the test.
std::map<unsigned, DbcMessage> parse_dbc(const std::string &path)
{
	std::ifstream in(path);
	EXPECT_TRUE(in.good()) << path;
	std::map<unsigned, DbcMessage> msgs;
	const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) (\w+)\s*$)");
	const std::regex sg(
		R"re(^ SG_ (\w+) : (\d+)\|(\d+)@([01])([+-]) \(([-0-9.eE]+),([-0-9.eE]+)\) \[([-0-9.eE]+)\|([-0-9.eE]+)\] "([^"]*)" (\w+)\s*$)re");
	const std::regex val(R"(^VAL_ (\d+) (\w+) (.*);\s*$)");
	const std::regex pair(R"re((\d+) "([^"]*)")re");
	std::string line;
	DbcMessage *cur = nullptr;
	int lineno = 0;
	while (std::getline(in, line)) {
		lineno++;
		std::smatch m;
		if (std::regex_match(line, m, bo)) {
			DbcMessage msg;
			msg.id = std::stoul(m[1]);
			msg.name = m[2];
			msg.dlc = std::stoi(m[3]);
			msg.sender = m[4];
			EXPECT_EQ(msgs.count(msg.id), 0u) << "duplicate BO_ at line " << lineno;
			cur = &(msgs[msg.id] = msg);
		} else if (line.rfind(" SG_", 0) == 0) {
			EXPECT_TRUE(std::regex_match(line, m, sg)) << "line " << lineno << ": " << line;
			EXPECT_NE(cur, nullptr) << "SG_ before BO_ at line " << lineno;
			if (!cur || m.empty())
				continue;
			DbcSignal s;
			s.name = m[1];
			s.start = std::stoi(m[2]);
			s.length = std::stoi(m[3]);
			s.little_endian = m[4] == "1";
			s.is_signed = m[5] == "-";
			s.factor = std::stod(m[6]);
			s.offset = std::stod(m[7]);
			s.min = std::stod(m[8]);
			s.max = std::stod(m[9]);
			s.unit = m[10];
			s.receiver = m[11];
			cur->signals.push_back(s);
		} else if (line.rfind("VAL_ ", 0) == 0) {
			EXPECT_TRUE(std::regex_match(line, m, val)) << "line " << lineno;
			if (m.empty())
				continue;
			unsigned id = std::stoul(m[1]);
			EXPECT_EQ(msgs.count(id), 1u) << "VAL_ for unknown message, line " << lineno;
			if (!msgs.count(id))
				continue;
			bool found = false;
			for (auto &s : msgs[id].signals)
				if (s.name == m[2].str()) {
					found = true;
					std::string rest = m[3];
					for (std::sregex_iterator it(rest.begin(), rest.end(), pair), end;
					     it != end; ++it)
						s.values[std::stoul((*it)[1])] = (*it)[2];
				}
			EXPECT_TRUE(found) << "VAL_ for unknown signal, line " << lineno;
		} else if (line.rfind("BO_", 0) == 0) {
			ADD_FAILURE() << "unparsed BO_ line " << lineno << ": " << line;
		} else {
			cur = line.empty() ? nullptr : cur;
		}
	}
	return msgs;
}

TEST(BoothBus, TableMatchesDbc)
{
	auto dbc = parse_dbc(DOPPEL_BOOTH_DBC);
	size_t n;
	const booth_message *tab = booth_bus_messages(&n);
	ASSERT_EQ(dbc.size(), n) << "message count differs between the DBC and the code";
	for (size_t i = 0; i < n; i++) {
		const booth_message &c = tab[i];
		SCOPED_TRACE(c.name);
		ASSERT_EQ(dbc.count(c.id), 1u) << "0x" << std::hex << c.id << " missing in the DBC";
		const DbcMessage &d = dbc[c.id];
		EXPECT_EQ(d.name, c.name);
		EXPECT_EQ(d.dlc, c.dlc);
		EXPECT_EQ(d.sender, c.sender);
		ASSERT_EQ(d.signals.size(), c.nsignals);
		for (size_t k = 0; k < c.nsignals; k++) {
			const booth_signal &cs = c.signals[k];
			const DbcSignal &ds = d.signals[k];
			SCOPED_TRACE(cs.name);
			EXPECT_EQ(ds.name, cs.name);
			EXPECT_EQ(ds.start, cs.start_bit);
			EXPECT_EQ(ds.length, cs.length);
			EXPECT_TRUE(ds.little_endian);
			EXPECT_FALSE(ds.is_signed);
			EXPECT_DOUBLE_EQ(ds.factor, cs.factor);
			EXPECT_DOUBLE_EQ(ds.offset, cs.offset);
			EXPECT_DOUBLE_EQ(ds.min, cs.min);
			EXPECT_DOUBLE_EQ(ds.max, cs.max);
			EXPECT_EQ(ds.unit, cs.unit);
			EXPECT_NE(ds.receiver, d.sender);
			EXPECT_LE(cs.start_bit + cs.length, 8 * c.dlc) << "signal past the DLC";
			ASSERT_EQ(ds.values.size(), cs.nvalues);
			for (size_t v = 0; v < cs.nvalues; v++) {
				ASSERT_EQ(ds.values.count(cs.values[v].raw), 1u);
				EXPECT_EQ(ds.values.at(cs.values[v].raw), cs.values[v].name);
			}
		}
		// Signals must not overlap.
		uint64_t used = 0;
		for (size_t k = 0; k < c.nsignals; k++) {
			uint64_t m = ((c.signals[k].length >= 64) ? ~0ull
								  : ((1ull << c.signals[k].length) - 1))
				     << c.signals[k].start_bit;
			EXPECT_EQ(used & m, 0u) << c.signals[k].name << " overlaps";
			used |= m;
		}
	}
	size_t nrx;
	const uint32_t *rx = booth_bus_rx_ids(&nrx);
	for (size_t i = 0; i < nrx; i++) {
		ASSERT_EQ(dbc.count(rx[i]), 1u);
		EXPECT_EQ(dbc[rx[i]].sender, "BOOTH_CTRL") << "the box receives only the controller's";
	}
}

std::vector<uint8_t> bytes(const bus_frame &f)
{
	return std::vector<uint8_t>(f.data, f.data + f.dlc);
}

// Byte layouts worked out by hand from the DBC (not from the packer).
TEST(BoothBus, StatusLayout)
{
	booth_status s{};
	s.fps = 100.0;               // 10000 = 0x2710
	s.cameras_ok = 0x07;
	s.cameras_total = 3;         // byte 3 bits 0-3
	s.player_present = true;     // byte 3 bit 4
	s.tracking = BOOTH_TRACK_TRACKING; // 2 -> byte 3 bits 5-7 = 0x40
	s.markers = 13;
	s.drops = 2;
	s.latency_p99_ms = 0.42;     // 42 = 0x002a
	bus_frame f;
	char err[128];
	ASSERT_EQ(booth_bus_encode_status(&s, &f, err, sizeof(err)), 0) << err;
	EXPECT_EQ(f.id, 0x101u);
	EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x10, 0x27, 0x07, 0x53, 0x0d, 0x02, 0x2a, 0x00}));
	booth_status back{};
	ASSERT_EQ(booth_bus_decode_status(&f, &back, err, sizeof(err)), 0) << err;
	EXPECT_NEAR(back.fps, 100.0, 1e-9);
	EXPECT_EQ(back.cameras_total, 3);
	EXPECT_TRUE(back.player_present);
	EXPECT_EQ(back.tracking, BOOTH_TRACK_TRACKING);
	EXPECT_NEAR(back.latency_p99_ms, 0.42, 1e-9);
}

TEST(BoothBus, HeartbeatLayout)
{
	booth_heartbeat h{};
	h.counter = 0xfe;
	h.state = BOOTH_BOX_IN_GAME;
	h.uptime_s = 0x01020304;
	h.proto_version = BOOTH_BUS_PROTO_VERSION;
	bus_frame f;
	ASSERT_EQ(booth_bus_encode_heartbeat(&h, &f, nullptr, 0), 0);
	EXPECT_EQ(f.id, 0x100u);
	EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0xfe, 0x02, 0x04, 0x03, 0x02, 0x01, 0x01}));
	booth_heartbeat back{};
	ASSERT_EQ(booth_bus_decode_heartbeat(&f, &back, nullptr, 0), 0);
	EXPECT_EQ(back.uptime_s, 0x01020304u);
	EXPECT_EQ(back.counter, 0xfe);
}

// Commands as a booth controller would send them: raw bytes in, command out.
struct CmdCase {
	const char *legend;
	uint32_t id;
	std::vector<uint8_t> data;
	int rc;
	booth_command_kind kind;
	int a, b; // start/level/pattern, mode/mask
};

const CmdCase cmd_cases[] = {
	{"game start, mode 3", 0x200, {0x01, 0x03}, 0, BOOTH_CMD_GAME, 1, 3},
	{"game stop", 0x200, {0x00, 0x00}, 0, BOOTH_CMD_GAME, 0, 0},
	{"illuminator 75 % all cameras", 0x201, {75, 0x00}, 0, BOOTH_CMD_ILLUMINATOR, 75, 0},
	{"illuminator 100 % cameras 0,2", 0x201, {100, 0x05}, 0, BOOTH_CMD_ILLUMINATOR, 100, 5},
	{"test pattern strobe blink", 0x202, {2, 0}, 0, BOOTH_CMD_TEST_PATTERN, 2, 0},
	{"game command 2 (only 0/1 exist)", 0x200, {0x02, 0x00}, -EBADMSG, BOOTH_CMD_GAME, 0, 0},
	{"illuminator 101 %", 0x201, {101, 0x00}, -EBADMSG, BOOTH_CMD_ILLUMINATOR, 0, 0},
	{"test pattern 4 (unknown)", 0x202, {4, 0}, -EBADMSG, BOOTH_CMD_TEST_PATTERN, 0, 0},
	{"game, 1 byte (DLC 2 expected)", 0x200, {0x01}, -EBADMSG, BOOTH_CMD_GAME, 0, 0},
	{"game, 8 bytes", 0x200, {1, 0, 0, 0, 0, 0, 0, 0}, -EBADMSG, BOOTH_CMD_GAME, 0, 0},
	{"heartbeat is not a command", 0x100, {0, 0, 0, 0, 0, 0, 1}, -ENOMSG, BOOTH_CMD_GAME, 0, 0},
	{"unknown id 0x7ff", 0x7ff, {}, -ENOMSG, BOOTH_CMD_GAME, 0, 0},
};

TEST(BoothBus, DecodeCommands)
{
	for (const auto &c : cmd_cases) {
		SCOPED_TRACE(c.legend);
		bus_frame f{};
		f.id = c.id;
		f.dlc = (uint8_t)c.data.size();
		if (!c.data.empty())
			std::memcpy(f.data, c.data.data(), c.data.size());
		booth_command cmd{};
		char err[128] = "";
		int rc = booth_bus_decode_command(&f, &cmd, err, sizeof(err));
		EXPECT_EQ(rc, c.rc) << err;
		if (rc != 0) {
			EXPECT_NE(err[0], '\0') << "an error must say why";
			continue;
		}
		EXPECT_EQ(cmd.kind, c.kind);
		switch (cmd.kind) {
		case BOOTH_CMD_GAME:
			EXPECT_EQ(cmd.u.game.start, c.a != 0);
			EXPECT_EQ(cmd.u.game.mode, c.b);
			break;
		case BOOTH_CMD_ILLUMINATOR:
			EXPECT_EQ(cmd.u.illuminator.level_pct, c.a);
			EXPECT_EQ(cmd.u.illuminator.camera_mask, c.b);
			break;
		case BOOTH_CMD_TEST_PATTERN:
			EXPECT_EQ(cmd.u.test_pattern.pattern, c.a);
			EXPECT_EQ(cmd.u.test_pattern.camera_mask, c.b);
			break;
		}
		// And back: the same bytes.
		bus_frame g;
		ASSERT_EQ(booth_bus_encode_command(&cmd, &g, err, sizeof(err)), 0) << err;
		EXPECT_EQ(g.id, f.id);
		EXPECT_EQ(bytes(g), c.data);
	}
}

TEST(BoothBus, RejectsFrameKinds)
{
	bus_frame f{};
	f.id = 0x201;
	f.dlc = 2;
	f.data[0] = 10;
	booth_command cmd;
	char err[128];
	f.flags = BUS_FRAME_RTR;
	EXPECT_EQ(booth_bus_decode_command(&f, &cmd, err, sizeof(err)), -EBADMSG);
	EXPECT_NE(std::strstr(err, "remote"), nullptr) << err;
	f.flags = BUS_FRAME_EXTENDED; // 0x201 as a 29-bit id is another message
	EXPECT_EQ(booth_bus_decode_command(&f, &cmd, err, sizeof(err)), -ENOMSG);
}

TEST(BoothBus, ReservedBitsRejected)
{
	// Heartbeat: all 56 bits are used. Status: all 64 used. So take a
	// message with fewer signals than bits: none here has padding inside
	// its DLC, which this test pins down (a new message with padding must
	// keep the check working).
	size_t n;
	const booth_message *tab = booth_bus_messages(&n);
	for (size_t i = 0; i < n; i++) {
		unsigned bits = 0;
		for (size_t k = 0; k < tab[i].nsignals; k++)
			bits += tab[i].signals[k].length;
		EXPECT_EQ(bits, 8u * tab[i].dlc) << tab[i].name << " has padding bits";
	}
	// A synthetic message with padding, through the generic unpacker.
	static const booth_signal sig[] = {{"a", 0, 4, 1, 0, 0, 15, "", nullptr, 0}};
	booth_message m{0x123, "T", 1, "X", sig, 1};
	bus_frame f{};
	f.id = 0x123;
	f.dlc = 1;
	f.data[0] = 0x15;
	double v;
	char err[128];
	EXPECT_EQ(booth_bus_unpack(&m, &f, &v, err, sizeof(err)), -EBADMSG);
	EXPECT_NE(std::strstr(err, "reserved"), nullptr) << err;
	f.data[0] = 0x05;
	EXPECT_EQ(booth_bus_unpack(&m, &f, &v, err, sizeof(err)), 0);
	EXPECT_EQ(v, 5);
}

TEST(BoothBus, EncodeRangeErrors)
{
	char err[128];
	bus_frame f;
	booth_status s{};
	s.cameras_total = 9;
	EXPECT_EQ(booth_bus_encode_status(&s, &f, err, sizeof(err)), -ERANGE);
	EXPECT_NE(std::strstr(err, "cameras_total"), nullptr) << err;
	s.cameras_total = 3;
	s.tracking = 5;
	EXPECT_EQ(booth_bus_encode_status(&s, &f, err, sizeof(err)), -ERANGE);
	s.tracking = 0;
	s.fps = NAN;
	EXPECT_EQ(booth_bus_encode_status(&s, &f, err, sizeof(err)), -ERANGE);
	s.fps = 1e6; // measurements clamp at the top of the range
	EXPECT_EQ(booth_bus_encode_status(&s, &f, err, sizeof(err)), 0);
	booth_status back;
	ASSERT_EQ(booth_bus_decode_status(&f, &back, err, sizeof(err)), 0);
	EXPECT_NEAR(back.fps, 655.35, 1e-9);
	booth_heartbeat h{};
	h.state = 4;
	EXPECT_EQ(booth_bus_encode_heartbeat(&h, &f, err, sizeof(err)), -ERANGE);
	booth_command c{};
	c.kind = BOOTH_CMD_ILLUMINATOR;
	c.u.illuminator.level_pct = 120;
	EXPECT_EQ(booth_bus_encode_command(&c, &f, err, sizeof(err)), -ERANGE);
	EXPECT_NE(std::strstr(err, "level"), nullptr) << err;
	double bad = 0.005; // not a multiple of the fps factor 0.01
	double v[8] = {bad, 0, 0, 0, 0, 0, 0, 0};
	EXPECT_EQ(booth_bus_pack(booth_bus_message(BOOTH_MSG_STATUS), v, &f, err, sizeof(err)),
		  -ERANGE);
}

TEST(BoothBus, CommandStrings)
{
	booth_command c{};
	char buf[64];
	c.kind = BOOTH_CMD_GAME;
	c.u.game.start = true;
	c.u.game.mode = 2;
	EXPECT_STREQ(booth_bus_command_str(&c, buf, sizeof(buf)), "game start mode 2");
	c.kind = BOOTH_CMD_TEST_PATTERN;
	c.u.test_pattern.pattern = BOOTH_PATTERN_CAMERA_ID;
	c.u.test_pattern.camera_mask = 0;
	EXPECT_STREQ(booth_bus_command_str(&c, buf, sizeof(buf)), "test pattern camera_id cameras 0x00");
}

} // namespace
