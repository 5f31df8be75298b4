// control/library_files.hpp - the I/O edge of the control library: motion
// clips, reaction clips with their sidecars, the reaction database index
// and scripted hits, read from files (never compiled in). Every reader
// throws io::InputError "FILE[:LINE]: FIELD: PROBLEM".
//
// Reaction clip: NAME.bvh written by io::writeBvh (joints named like the
// model's segments, metres) with the sidecar NAME.json
//   {"format": "doppel-reaction", "version": 1,
//    "impact": {"t": s, "segment": name, "direction": [x,y,z], "impulse": N s},
//    "outcome": "recover" | "step" | "fall", "keytimes": {...}}
// (data/motions/reactions/README.md). Keytimes and the index key are
// computed from the motion (reaction_db.hpp) with the sidecar's impact.t as
// the first keytime. The generator's sidecar keytimes refine them: "step"
// (the first protective step, or null) is phase2, "settled" is phase3 of a
// recover/step clip, "ground" (first non-foot floor contact) bounds phase3
// of a fall from above; keys named impact, key, phase2, phase3 or end
// replace the computed ones outright.
//
// Reaction database index (written by `doppel-host build-db`):
//   {"format": "doppel-reaction-db", "version": 1, "key_layout": "...",
//    "clips": [{"file": "NAME.bvh" (relative to the index's folder),
//               "outcome", "keytimes": {impact, key, phase2, phase3, end},
//               "key": [17 numbers]}]}
//
// HITS.jsonl: one object per line {"t": s, "segment": name,
// "direction": [x, y, z] (world, not zero), "impulse": N s}; t in
// [0, 1e6], impulse in (0, 1000], times not decreasing.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "control/coordinator.hpp"
#include "control/impact.hpp"
#include "control/motion_clip.hpp"
#include "control/reaction_db.hpp"

namespace doppel::control {

// A CMU clip through a joint map file (io/joint_map.hpp).
MotionClip loadMappedClip(const std::string &bvhPath, const std::string &jointMapPath);
// A clip of our model written by io::writeBvh.
MotionClip loadModelClip(const std::string &bvhPath);

// A reaction clip and its sidecar (bvh path with .json instead of .bvh),
// analysed.
ReactionClip loadReactionClip(const std::string &bvhPath);

// The index file of build-db.
void writeReactionIndex(const std::string &indexPath, const std::vector<std::string> &clipFiles,
			const std::vector<ReactionClip> &clips);
// Reads the index and the clips it names into @library.
void loadReactionIndex(const std::string &indexPath, MotionLibrary &library);

std::vector<Impact> loadHits(const std::string &path);

// The walking motion from the default example clips
// (walk::defaultExampleNames()) in @cmuDir, retargeted to the avatar's
// skeleton (walk::WalkMotionOptions::avatar). Throws io::InputError.
std::unique_ptr<walk::WalkMotion> loadWalkMotion(const std::string &cmuDir, const std::string &jointMapPath,
						 const model::Skeleton &avatar);

// Write @text to @path atomically (a temporary file in the same folder,
// checked writes and close, then rename). Throws io::InputError.
void writeFileAtomic(const std::string &path, const std::string &text);

} // namespace doppel::control
