// doppel-gen-reactions: generate the reaction database clips (issue 11 item
// 6) by pushing the MuJoCo ragdoll of physics/ragdoll.hpp from a standing
// pose: every pushed segment x direction x impulse size gives one BVH clip
// and its doppel-reaction JSON sidecar (data/motions/reactions/README.md).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "io/bvh.hpp"
#include "physics/ragdoll.hpp"

using namespace doppel;

namespace {

const char *kHelp =
	"usage: doppel-gen-reactions [--out DIR] [--seed N] [--directions N] [--sizes LIST]\n"
	"                            [--segments LIST] [--bodies LIST] [--frame-rate HZ]\n"
	"                            [--duration S] [--push-time S] [--no-stepping]\n"
	"                            [--mjcf FILE] [--quiet]\n"
	"Push a PD-driven MuJoCo ragdoll of the human model from a standing pose and\n"
	"write one clip per pushed segment x direction x impulse: DIR/NAME.bvh (metres)\n"
	"and DIR/NAME.json (format doppel-reaction, version 1). NAME is\n"
	"SEGMENT_aANGLE_SIZE, ANGLE the push direction in degrees from the body's\n"
	"forward axis (+Z) towards its left (+X): a000 pushes from behind, a180 from\n"
	"the front. The outcome (recover, step, fall) is what the simulation did.\n"
	"Deterministic: the same options and seed give the same files.\n"
	"\n"
	"  --out DIR          output folder (default data/motions/reactions)\n"
	"  --seed N           stance jitter and tie-breaks (default 1)\n"
	"  --directions N     horizontal directions, evenly spaced (default 8)\n"
	"  --sizes LIST       impulses in N s, comma-separated, smallest first; each\n"
	"                     clip is named by its index: s, m, l, then x3, x4 ...\n"
	"                     (default 10,28,110)\n"
	"  --segments LIST    pushed segments (default chest,pelvis,head); the head's\n"
	"                     impulses are halved (it weighs 7 % of the body)\n"
	"  --bodies LIST      bodies, cycled over directions and sizes: average (1.75 m, 75 kg),\n"
	"                     small (1.60 m, 55 kg), large (1.88 m, 95 kg)\n"
	"                     (default average,small,large)\n"
	"  --frame-rate HZ    recorded frames per second, a divisor of 1200 (default 60)\n"
	"  --duration S       longest clip, seconds (default 3.0)\n"
	"  --push-time S      the push is a constant force over S seconds (default\n"
	"                     0.03: a blow, as the avatar's impacts are)\n"
	"  --no-stepping      disable the protective steps\n"
	"  --mjcf FILE        also write the ragdoll's MJCF model (first body)\n"
	"  --quiet            no per-clip line\n";

struct Body {
	std::string name;
	double stature, mass;
};
const Body kBodies[] = {{"average", 1.75, 75.0}, {"small", 1.60, 55.0}, {"large", 1.88, 95.0}};

std::vector<std::string> split(const std::string &s)
{
	std::vector<std::string> out;
	std::stringstream ss(s);
	std::string item;
	while (std::getline(ss, item, ','))
		out.push_back(item);
	return out;
}

// Write @text to @path atomically (temporary file in the same folder, then
// rename). Returns an error message, empty on success.
std::string writeAtomically(const std::string &path, const std::string &text)
{
	const std::string tmp = path + ".tmp";
	{
		std::ofstream out(tmp, std::ios::binary);
		if (!out)
			return path + ": cannot create " + tmp + ": " + std::strerror(errno);
		out << text;
		out.close();
		if (!out) {
			std::remove(tmp.c_str());
			return path + ": write failed";
		}
	}
	if (std::rename(tmp.c_str(), path.c_str()) != 0) {
		std::string err = path + ": rename failed: " + std::strerror(errno);
		std::remove(tmp.c_str());
		return err;
	}
	return {};
}

nlohmann::json optionalTime(const std::optional<double> &t)
{
	return t ? nlohmann::json(std::round(*t * 1000.0) / 1000.0) : nlohmann::json(nullptr);
}
double ms(double t) { return std::round(t * 1000.0) / 1000.0; }
double round6(double v) { return std::round(v * 1e6) / 1e6; }

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv,
		       {"--out", "--seed", "--directions", "--sizes", "--segments", "--bodies", "--frame-rate",
			"--duration", "--push-time", "--mjcf"},
		       {"--no-stepping", "--quiet"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	const std::string out = args.str("--out", cli::dataPath("motions/reactions"));
	const double seed = args.num("--seed", 1, 0, 4294967295.0);
	const int directions = static_cast<int>(args.num("--directions", 8, 1, 360));
	const double frameRate = args.num("--frame-rate", 60, 1, 1200);
	const double duration = args.num("--duration", 3.0, 1.0, 30.0);
	const double pushTime = args.num("--push-time", 0.03, 0.001, 1.0);
	if (!args.error().empty()) {
		std::fprintf(stderr, "doppel-gen-reactions: %s\n", args.error().c_str());
		return 2;
	}
	if (seed != std::floor(seed) || directions != args.num("--directions", 8, 1, 360)) {
		std::fprintf(stderr, "doppel-gen-reactions: --seed and --directions take whole numbers\n");
		return 2;
	}
	const double perFrame = 1200.0 / frameRate;
	if (std::abs(perFrame - std::round(perFrame)) > 1e-9) {
		std::fprintf(stderr, "doppel-gen-reactions: --frame-rate: %g does not divide 1200\n", frameRate);
		return 2;
	}
	std::vector<double> sizes;
	for (const std::string &s : split(args.str("--sizes", "10,28,110"))) {
		char *end = nullptr;
		double v = std::strtod(s.c_str(), &end);
		if (s.empty() || *end != '\0' || !(v > 0.0 && v <= 1000.0)) {
			std::fprintf(stderr, "doppel-gen-reactions: --sizes: '%s' is not an impulse in (0, 1000] N s\n",
				     s.c_str());
			return 2;
		}
		sizes.push_back(v);
	}
	std::vector<int> segments;
	for (const std::string &s : split(args.str("--segments", "chest,pelvis,head"))) {
		auto seg = model::segmentFromName(s);
		if (!seg) {
			std::fprintf(stderr, "doppel-gen-reactions: --segments: '%s' is not a segment name\n", s.c_str());
			return 2;
		}
		segments.push_back(*seg);
	}
	std::vector<Body> bodies;
	for (const std::string &s : split(args.str("--bodies", "average,small,large"))) {
		bool found = false;
		for (const Body &b : kBodies)
			if (b.name == s) {
				bodies.push_back(b);
				found = true;
			}
		if (!found) {
			std::fprintf(stderr, "doppel-gen-reactions: --bodies: '%s' is not average, small or large\n",
				     s.c_str());
			return 2;
		}
	}
	if (sizes.empty() || segments.empty() || bodies.empty()) {
		std::fprintf(stderr, "doppel-gen-reactions: --sizes, --segments and --bodies need an entry\n");
		return 2;
	}
	struct stat st;
	if (stat(out.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
		std::fprintf(stderr, "doppel-gen-reactions: --out: %s is not a folder\n", out.c_str());
		return 2;
	}
	auto skeletonOf = [](const Body &b) {
		model::Proportions p;
		p.stature = b.stature;
		p.mass = b.mass;
		return model::makeSkeleton(p);
	};
	if (args.has("--mjcf")) {
		std::string err = writeAtomically(args.str("--mjcf", ""), physics::ragdollMjcf(skeletonOf(bodies[0])));
		if (!err.empty()) {
			std::fprintf(stderr, "doppel-gen-reactions: --mjcf: %s\n", err.c_str());
			return 1;
		}
	}
	physics::ReactionOptions opt;
	opt.frameRate = frameRate;
	opt.maxDuration = duration;
	opt.stepping = !args.has("--no-stepping");
	const bool quiet = args.has("--quiet");
	static const char *kSizeNames[] = {"s", "m", "l"};
	int clipIndex = 0, counts[3] = {0, 0, 0};
	for (size_t g = 0; g < segments.size(); ++g)
		for (int k = 0; k < directions; ++k)
			for (size_t si = 0; si < sizes.size(); ++si, ++clipIndex) {
				// Bodies cycle so that every size meets every body.
				const int seg = segments[g];
				const Body &body = bodies[(g + static_cast<size_t>(k) + si) % bodies.size()];
				const model::Skeleton skel = skeletonOf(body);
				const double angle = 360.0 * k / directions;
				const double a = angle * M_PI / 180.0;
				physics::Push push;
				push.segment = seg;
				push.direction = model::Vec3(std::sin(a), 0.0, std::cos(a));
				push.impulse = sizes[si] * (seg == model::kHead ? 0.5 : 1.0);
				push.duration = pushTime;
				// One seed per clip, so a clip does not change when others are added.
				opt.seed = static_cast<std::uint64_t>(seed) * 1000003u + static_cast<std::uint64_t>(clipIndex);
				char name[64];
				std::snprintf(name, sizeof name, "%s_a%03d_%s", std::string(model::segmentName(seg)).c_str(),
					      static_cast<int>(std::lround(angle)),
					      si < 3 ? kSizeNames[si] : ("x" + std::to_string(si)).c_str());
				physics::ReactionClip clip;
				try {
					clip = physics::simulateReaction(skel, push, opt);
				} catch (const std::exception &e) {
					std::fprintf(stderr, "doppel-gen-reactions: %s: %s\n", name, e.what());
					return 1;
				}
				std::ostringstream bvh;
				io::writeBvh(bvh, skel, clip.frames, clip.frameTime);
				nlohmann::ordered_json j;
				j["format"] = "doppel-reaction";
				j["version"] = 1;
				j["impact"] = {{"t", ms(clip.keytimes.impact)},
					       {"segment", model::segmentName(seg)},
					       {"direction", {round6(push.direction.x), 0.0, round6(push.direction.z)}},
					       {"impulse", push.impulse}};
				j["outcome"] = physics::outcomeName(clip.outcome);
				j["body"] = {{"name", body.name}, {"stature", body.stature}, {"mass", body.mass}};
				j["keytimes"] = {{"impact", ms(clip.keytimes.impact)},
						 {"step", optionalTime(clip.keytimes.step)},
						 {"ground", optionalTime(clip.keytimes.ground)},
						 {"settled", ms(clip.keytimes.settled)}};
				const std::string base = out + "/" + name;
				std::string err = writeAtomically(base + ".bvh", bvh.str());
				if (err.empty())
					err = writeAtomically(base + ".json", j.dump(1, '\t') + "\n");
				if (!err.empty()) {
					std::fprintf(stderr, "doppel-gen-reactions: %s\n", err.c_str());
					return 1;
				}
				++counts[static_cast<int>(clip.outcome)];
				if (!quiet)
					std::printf("%-18s %-7s %6.1f N s  %-7s steps %d  %.2f s  limit excess %.3f rad\n", name,
						    body.name.c_str(), push.impulse, physics::outcomeName(clip.outcome),
						    clip.steps, clip.frameTime * (clip.frames.size() - 1), clip.maxLimitExcess);
			}
	std::printf("%d clips: %d recover, %d step, %d fall\n", clipIndex, counts[0], counts[1], counts[2]);
	return 0;
}
