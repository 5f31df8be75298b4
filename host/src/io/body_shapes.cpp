#include "io/body_shapes.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "io/bvh.hpp"
#include "io/input_error.hpp"

namespace doppel::io {

std::vector<SubjectShape> loadSubjectShapes(const std::string &dir, const JointMap &map)
{
	namespace fs = std::filesystem;
	std::error_code ec;
	if (!fs::is_directory(dir, ec))
		throw InputError(dir + ": not a folder");
	std::vector<fs::path> files;
	for (const auto &e : fs::directory_iterator(dir, ec))
		if (e.path().extension() == ".bvh")
			files.push_back(e.path());
	std::sort(files.begin(), files.end());
	if (files.empty())
		throw InputError(dir + ": no .bvh files");
	JointMap restOnly = map;
	restOnly.dropFirstFrames = 0;
	std::vector<SubjectShape> out;
	for (const fs::path &f : files) {
		MappedClip clip(loadBvh(f.string()), restOnly, f.string());
		SubjectShape s;
		s.name = f.stem().string();
		try {
			s.shape = model::bodyShapeOf(clip.skeleton(), &s.stature);
		} catch (const std::invalid_argument &e) {
			throw InputError(f.string() + ": " + e.what());
		}
		out.push_back(s);
	}
	return out;
}

} // namespace doppel::io
