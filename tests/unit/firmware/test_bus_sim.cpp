// The booth bus twin: socketpair transport with CAN_RAW-like filters and
// loopback, candump replay at the log's pace, and the recorder whose log
// replays to the same received frames.
#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" {
#include "hal/booth_bus.h"
#include "hal/bus_record.h"
#include "hal/candump.h"
#include "hal/sim/bus_sim.h"
}

namespace {

bus_config box_config(const char *ifname = "")
{
	bus_config c;
	std::memset(&c, 0, sizeof(c)); // bus_config_default() is in doppel::hal
	std::snprintf(c.ifname, sizeof(c.ifname), "%s", ifname);
	size_t n;
	const uint32_t *rx = booth_bus_rx_ids(&n);
	for (size_t i = 0; i < n; i++) {
		c.filters[i].id = rx[i];
		c.filters[i].mask = 0x7ff;
	}
	c.nfilters = (int)n;
	return c;
}

bus_frame command(booth_command_kind kind, int a, int b)
{
	booth_command c{};
	c.kind = kind;
	if (kind == BOOTH_CMD_GAME) {
		c.u.game.start = a != 0;
		c.u.game.mode = (uint8_t)b;
	} else if (kind == BOOTH_CMD_ILLUMINATOR) {
		c.u.illuminator.level_pct = (uint8_t)a;
		c.u.illuminator.camera_mask = (uint8_t)b;
	} else {
		c.u.test_pattern.pattern = (uint8_t)a;
		c.u.test_pattern.camera_mask = (uint8_t)b;
	}
	bus_frame f;
	EXPECT_EQ(booth_bus_encode_command(&c, &f, nullptr, 0), 0);
	return f;
}

std::string tmpdir()
{
	char t[] = "/tmp/doppel_bus_XXXXXX";
	const char *d = mkdtemp(t);
	return d ? d : "";
}

TEST(BusSim, FiltersAndLoopback)
{
	bus_config cfg = box_config();
	cfg.loopback = 1;
	bus_dev *bus;
	char err[256];
	ASSERT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), 0) << err;
	int peer = bus_sim_peer_fd(bus);
	ASSERT_GE(peer, 0);
	// The booth sends a heartbeat-id frame (not for the box), then a command.
	bus_frame other{};
	other.id = 0x100;
	other.dlc = 1;
	ASSERT_EQ(bus_sim_peer_send(peer, &other), 0);
	ASSERT_EQ(bus_sim_peer_send(peer, &(const bus_frame &)command(BOOTH_CMD_ILLUMINATOR, 60, 1)), 0);
	bus_frame f;
	ASSERT_EQ(bus_sim_ops.receive(bus, &f, 500), 1);
	EXPECT_EQ(f.id, (uint32_t)BOOTH_MSG_ILLUMINATOR) << "0x100 must be filtered out";
	EXPECT_GT(f.t_ns, 0u);
	booth_command cmd;
	ASSERT_EQ(booth_bus_decode_command(&f, &cmd, err, sizeof(err)), 0) << err;
	EXPECT_EQ(cmd.u.illuminator.level_pct, 60);
	EXPECT_EQ(bus_sim_ops.receive(bus, &f, 0), 0) << "nothing else";

	// The box's status reaches the booth with the same bytes.
	booth_status st{};
	st.fps = 99.5;
	st.cameras_total = 3;
	st.cameras_ok = 7;
	bus_frame out;
	ASSERT_EQ(booth_bus_encode_status(&st, &out, err, sizeof(err)), 0);
	ASSERT_EQ(bus_sim_ops.send(bus, &out), 0);
	bus_frame got;
	ASSERT_EQ(bus_sim_peer_receive(peer, &got, 500), 1);
	EXPECT_EQ(got.id, out.id);
	EXPECT_EQ(std::memcmp(got.data, out.data, 8), 0);
	// Loopback: a sent frame that passes our filters comes back to us.
	ASSERT_EQ(bus_sim_ops.send(bus, &(const bus_frame &)command(BOOTH_CMD_GAME, 1, 0)), 0);
	ASSERT_EQ(bus_sim_ops.receive(bus, &f, 500), 1);
	EXPECT_EQ(f.id, (uint32_t)BOOTH_MSG_GAME);

	bus_frame bad{};
	bad.id = 0x800; // 12 bits in a standard frame
	EXPECT_EQ(bus_sim_ops.send(bus, &bad), -EINVAL);
	bad.id = 0x10;
	bad.dlc = 9;
	EXPECT_EQ(bus_sim_ops.send(bus, &bad), -EINVAL);
	bus_sim_ops.close(bus);
}

TEST(BusSim, ReceiveTimesOut)
{
	bus_config cfg = box_config();
	bus_dev *bus;
	char err[256];
	ASSERT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), 0) << err;
	auto t0 = std::chrono::steady_clock::now();
	bus_frame f;
	EXPECT_EQ(bus_sim_ops.receive(bus, &f, 50), 0);
	auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
	EXPECT_GE(ms, 45);
	EXPECT_LT(ms, 1000);
	bus_sim_ops.close(bus);
}

TEST(BusSim, ReplayAtTheLogsPace)
{
	std::string dir = tmpdir();
	std::string log = dir + "/booth.log";
	{
		std::ofstream o(log);
		o << "# booth controller, three commands and a box heartbeat\n"
		  << "(1700000000.000000) can0 200#0102\n"
		  << "(1700000000.020000) can0 100#0100000000000001\n" // the box's own: filtered
		  << "(1700000000.080000) can0 201#3200\n"
		  << "(1700000000.160000) can0 202#0200\n";
	}
	bus_config cfg = box_config(("replay:" + log).c_str());
	bus_dev *bus;
	char err[256];
	auto t0 = std::chrono::steady_clock::now();
	ASSERT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), 0) << err;
	EXPECT_EQ(bus_sim_peer_fd(bus), -1) << "the replay thread owns the booth end";
	const uint32_t want[] = {BOOTH_MSG_GAME, BOOTH_MSG_ILLUMINATOR, BOOTH_MSG_TEST_PATTERN};
	const int at_ms[] = {0, 80, 160};
	for (int i = 0; i < 3; i++) {
		bus_frame f;
		ASSERT_EQ(bus_sim_ops.receive(bus, &f, 2000), 1) << i;
		auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
		EXPECT_EQ(f.id, want[i]);
		EXPECT_GE(ms, at_ms[i] - 5) << "frame " << i << " came early";
		EXPECT_LT(ms, at_ms[i] + 500) << "frame " << i << " came late";
	}
	// The box can keep sending: the replay thread drains it.
	for (int i = 0; i < 200; i++)
		ASSERT_EQ(bus_sim_ops.send(bus, &(const bus_frame &)command(BOOTH_CMD_GAME, 0, 0)), 0) << i;
	bus_sim_ops.close(bus);

	// A bad log fails open() with file:line.
	{
		std::ofstream o(log);
		o << "(1.000000) can0 200#0102\n(1.1) can0 2001#00\n";
	}
	cfg = box_config(("replay:" + log).c_str());
	EXPECT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::strstr(err, (log + ":2:").c_str()), nullptr) << err;
	{
		std::ofstream o(log);
		o << "(2.000000) can0 200#0102\n(1.000000) can0 200#0102\n";
	}
	EXPECT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::strstr(err, "backwards"), nullptr) << err;
	cfg = box_config(("replay:" + dir + "/none.log").c_str());
	EXPECT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), -ENOENT);
	unlink(log.c_str());
	rmdir(dir.c_str());
}

TEST(BusRecord, RecordThenReplay)
{
	std::string dir = tmpdir();
	std::string log = dir + "/rec.log";
	bus_config cfg = box_config();
	bus_dev *inner, *bus;
	char err[256];
	ASSERT_EQ(bus_sim_ops.open(&inner, &cfg, err, sizeof(err)), 0) << err;
	int peer = bus_sim_peer_fd(inner);
	ASSERT_EQ(bus_record_wrap(&bus, inner, log.c_str(), "can0", err, sizeof(err)), 0) << err;
	std::vector<bus_frame> sent_by_booth = {command(BOOTH_CMD_GAME, 1, 4),
						command(BOOTH_CMD_ILLUMINATOR, 100, 0),
						command(BOOTH_CMD_TEST_PATTERN, 1, 2)};
	booth_heartbeat hb{};
	hb.proto_version = 1;
	bus_frame hbf;
	ASSERT_EQ(booth_bus_encode_heartbeat(&hb, &hbf, nullptr, 0), 0);
	for (const auto &f : sent_by_booth) {
		ASSERT_EQ(bus_sim_peer_send(peer, &f), 0);
		bus_frame g;
		ASSERT_EQ(bus->ops->receive(bus, &g, 500), 1);
		ASSERT_EQ(bus->ops->send(bus, &hbf), 0);
		usleep(20000);
	}
	EXPECT_EQ(bus->ops->poll_fd(bus), inner->ops->poll_fd(inner));
	bus->ops->close(bus); // closes inner, commits the log

	// The log: 6 lines, received and sent interleaved.
	candump_reader *rd;
	ASSERT_EQ(candump_reader_open(&rd, log.c_str(), err, sizeof(err)), 0) << err;
	candump_record r;
	std::vector<uint32_t> ids;
	while (candump_reader_next(rd, &r, err, sizeof(err)) == 1)
		ids.push_back(r.frame.id);
	candump_reader_close(rd);
	EXPECT_EQ(ids, (std::vector<uint32_t>{0x200, 0x100, 0x201, 0x100, 0x202, 0x100}));

	// Replayed with the box's filters: the booth's frames, byte for byte.
	cfg = box_config(("replay:" + log).c_str());
	ASSERT_EQ(bus_sim_ops.open(&bus, &cfg, err, sizeof(err)), 0) << err;
	for (const auto &want : sent_by_booth) {
		bus_frame g;
		ASSERT_EQ(bus_sim_ops.receive(bus, &g, 2000), 1);
		EXPECT_EQ(g.id, want.id);
		EXPECT_EQ(g.dlc, want.dlc);
		EXPECT_EQ(std::memcmp(g.data, want.data, want.dlc), 0);
	}
	bus_frame g;
	EXPECT_EQ(bus_sim_ops.receive(bus, &g, 100), 0) << "heartbeats are filtered";
	bus_sim_ops.close(bus);

	EXPECT_EQ(bus_record_wrap(&bus, nullptr, log.c_str(), "two words", err, sizeof(err)), -EINVAL);
	unlink(log.c_str());
	rmdir(dir.c_str());
}

} // namespace
