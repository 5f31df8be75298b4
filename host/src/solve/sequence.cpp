#include "solve/sequence.hpp"

namespace doppel::solve {

std::vector<SolveResult> solveSequence(const std::vector<MarkerFrame> &frames, const MarkerSet &set,
				       const SequenceOptions &options, CalibrationReport *report,
				       PerformerModel *performer)
{
	// The calibrator keeps every frame seen (bounded), so refining adds only
	// the new ones.
	PerformerCalibrator calibrator(set, options.calibration);
	size_t fed = 0;
	for (; fed < frames.size() && frames[fed].t - frames.front().t <= options.calibrationSeconds; ++fed)
		calibrator.add(frames[fed]);
	PerformerModel pm = calibrator.calibrate(report);
	PoseSolver solver(pm, options.solver);
	std::vector<SolveResult> out;
	out.reserve(frames.size());
	// Refinement: the player keeps moving, so every refineSeconds the
	// calibration runs again on everything seen so far (never on frames
	// still to come) and the solver continues with the refined model.
	double nextRefine = frames.empty() ? 0.0 : frames.front().t + options.calibrationSeconds + options.refineSeconds;
	for (size_t i = 0; i < frames.size(); ++i) {
		const MarkerFrame &f = frames[i];
		if (options.refineSeconds > 0.0 && f.t >= nextRefine) {
			for (; fed < i; ++fed)
				calibrator.add(frames[fed]);
			pm = calibrator.calibrate(report);
			solver.setPerformer(pm);
			while (nextRefine <= f.t)
				nextRefine += options.refineSeconds;
		}
		out.push_back(solver.solve(f));
	}
	if (performer)
		*performer = pm;
	return out;
}

} // namespace doppel::solve
