// doppel-eval: compare solved segment origins with ground truth: pooled
// figures, and the median and p95 per joint group.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>

#include "cli.hpp"
#include "io/input_error.hpp"
#include "io/posture_jsonl.hpp"
#include "solve/evaluation.hpp"

using namespace doppel;

namespace {

const char *kHelp =
	"usage: doppel-eval --truth truth.jsonl --solved posture.jsonl [options]\n"
	"Error of the 20 segment origins (posture JSONL, matched by frame number):\n"
	"the pooled figures, then the median and p95 per joint group (hips, knees,\n"
	"ankles, shoulders, elbows, wrists, head: the thigh, shin, foot, upper arm,\n"
	"forearm, hand and head origins) and pooled over all 20 origins.\n"
	"\n"
	"  --from-t S           score only the truth frames at t >= S seconds (e.g. the\n"
	"                       clip after doppel-fake's routine: its --info clip.start)\n"
	"  --min-frames N       warn when fewer than N frames are scored (default 100)\n"
	"  --per-segment        also print the median and p95 per segment\n"
	"  --true-swivel        also print the error with each elbow and knee turned\n"
	"                       about its limb axis to the swivel angle nearest the\n"
	"                       truth: what a perfect swivel rule would give there\n"
	"                       (the booth13 markers do not observe the swivel)\n"
	"  --max-median-cm X    exit 3 when the pooled median exceeds X cm\n"
	"  --max-p95-cm X       exit 3 when the pooled p95 exceeds X cm\n"
	"  --max-group-median-cm X  exit 3 when any joint group's median exceeds X cm\n";

std::vector<io::PostureRecord> load(const std::string &path)
{
	std::ifstream in = io::openInputFile(path);
	std::vector<io::PostureRecord> records = io::readPostureJsonl(in, path);
	if (records.empty())
		throw io::InputError(path + ": no posture lines");
	return records;
}

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv,
		       {"--truth", "--solved", "--max-median-cm", "--max-p95-cm", "--max-group-median-cm", "--from-t",
			"--min-frames"},
		       {"--per-segment", "--true-swivel"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	double maxMedian = args.num("--max-median-cm", 1e9, 0.0, 1e9);
	double maxP95 = args.num("--max-p95-cm", 1e9, 0.0, 1e9);
	double maxGroupMedian = args.num("--max-group-median-cm", 1e9, 0.0, 1e9);
	double fromT = args.num("--from-t", -1e300, -1e12, 1e12);
	long long minFrames = args.integer("--min-frames", 100, 0, 1000000000LL);
	if (!args.error().empty() || !args.has("--truth") || !args.has("--solved")) {
		std::fprintf(stderr, "doppel-eval: %s\n",
			     args.error().empty() ? "--truth and --solved are required" : args.error().c_str());
		return 2;
	}
	try {
		auto truth = load(args.str("--truth", ""));
		auto solved = load(args.str("--solved", ""));
		std::map<int64_t, const io::PostureRecord *> byFrame;
		for (const auto &r : solved)
			byFrame[r.frame] = &r;
		std::vector<solve::Origins> a, b;
		size_t scorable = 0;
		for (const auto &r : truth) {
			if (r.t < fromT)
				continue;
			++scorable;
			auto it = byFrame.find(r.frame);
			if (it == byFrame.end())
				continue;
			a.push_back(r.origins);
			b.push_back(it->second->origins);
		}
		if (scorable == 0)
			throw io::InputError(args.str("--truth", "") + ": no frames at t >= --from-t " +
					     args.str("--from-t", ""));
		if (a.empty())
			throw io::InputError(args.str("--truth", "") + " and " + args.str("--solved", "") +
					     ": no frame numbers in common");
		// Files of the same take match nearly frame for frame; a small share
		// means a wrong pair of files or a renumbered take.
		size_t fewer = std::min(scorable, solved.size());
		if (a.size() * 10 < fewer * 9)
			std::fprintf(stderr, "doppel-eval: warning: only %zu of %zu frames match by frame number\n",
				     a.size(), fewer);
		if (a.size() < static_cast<size_t>(minFrames))
			std::fprintf(stderr, "doppel-eval: warning: only %zu frames scored (fewer than --min-frames %lld)\n",
				     a.size(), minFrames);
		solve::ErrorStats st = solve::originErrors(a, b);
		std::printf("doppel-eval: %zu frames, %s\n", a.size(), st.summary().c_str());
		if (args.has("--per-segment"))
			for (int s = 0; s < model::kSegmentCount; ++s)
				std::printf("  %-10s median %6.2f cm  p95 %6.2f cm\n",
					    std::string(model::segmentName(s)).c_str(), st.segmentMedian[s] * 100.0,
					    st.segmentP95[s] * 100.0);
		solve::GroupErrors groups;
		groups.add(a, b);
		std::fputs(groups.table().c_str(), stdout);
		if (args.has("--true-swivel")) {
			std::vector<solve::Origins> swivelled;
			for (size_t i = 0; i < a.size(); ++i)
				swivelled.push_back(solve::withTrueSwivel(a[i], b[i]));
			std::printf("doppel-eval: with the true swivels: %s\n",
				    solve::originErrors(a, swivelled).summary().c_str());
		}
		if (std::fflush(stdout) != 0 || std::ferror(stdout))
			throw io::InputError("standard output: write error");
		bool groupOver = false;
		for (int g = 0; g < solve::kJointGroupCount; ++g)
			groupOver |= groups.group(static_cast<solve::JointGroup>(g)).median * 100.0 > maxGroupMedian;
		if (st.median * 100.0 > maxMedian || st.p95 * 100.0 > maxP95 || groupOver)
			return 3;
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-eval: %s\n", e.what());
		return 1;
	}
	return 0;
}
