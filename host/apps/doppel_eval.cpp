// doppel-eval: compare solved segment origins with ground truth.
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
	"Error of the 20 segment origins (posture JSONL, matched by frame number).\n"
	"\n"
	"  --per-segment        also print the median and p95 per segment\n"
	"  --true-swivel        also print the error with each elbow and knee turned\n"
	"                       about its limb axis to the swivel angle nearest the\n"
	"                       truth: what a perfect swivel rule would give there\n"
	"                       (the booth13 markers do not observe the swivel)\n"
	"  --max-median-cm X    exit 3 when the pooled median exceeds X cm\n"
	"  --max-p95-cm X       exit 3 when the pooled p95 exceeds X cm\n";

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
	cli::Args args(argc, argv, {"--truth", "--solved", "--max-median-cm", "--max-p95-cm"},
		       {"--per-segment", "--true-swivel"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	double maxMedian = args.num("--max-median-cm", 1e9, 0.0, 1e9);
	double maxP95 = args.num("--max-p95-cm", 1e9, 0.0, 1e9);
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
		for (const auto &r : truth) {
			auto it = byFrame.find(r.frame);
			if (it == byFrame.end())
				continue;
			a.push_back(r.origins);
			b.push_back(it->second->origins);
		}
		if (a.empty())
			throw io::InputError(args.str("--truth", "") + " and " + args.str("--solved", "") +
					     ": no frame numbers in common");
		// Files of the same take match nearly frame for frame; a small share
		// means a wrong pair of files or a renumbered take.
		size_t fewer = std::min(truth.size(), solved.size());
		if (a.size() * 10 < fewer * 9)
			std::fprintf(stderr, "doppel-eval: warning: only %zu of %zu frames match by frame number\n",
				     a.size(), fewer);
		solve::ErrorStats st = solve::originErrors(a, b);
		std::printf("doppel-eval: %zu frames, %s\n", a.size(), st.summary().c_str());
		if (args.has("--per-segment"))
			for (int s = 0; s < model::kSegmentCount; ++s)
				std::printf("  %-10s median %6.2f cm  p95 %6.2f cm\n",
					    std::string(model::segmentName(s)).c_str(), st.segmentMedian[s] * 100.0,
					    st.segmentP95[s] * 100.0);
		if (args.has("--true-swivel")) {
			std::vector<solve::Origins> swivelled;
			for (size_t i = 0; i < a.size(); ++i)
				swivelled.push_back(solve::withTrueSwivel(a[i], b[i]));
			std::printf("doppel-eval: with the true swivels: %s\n",
				    solve::originErrors(a, swivelled).summary().c_str());
		}
		if (std::fflush(stdout) != 0 || std::ferror(stdout))
			throw io::InputError("standard output: write error");
		if (st.median * 100.0 > maxMedian || st.p95 * 100.0 > maxP95)
			return 3;
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-eval: %s\n", e.what());
		return 1;
	}
	return 0;
}
