// io/body_shapes.hpp - body shapes (model/body_shape.hpp) of the BVH
// skeletons in a folder, through a joint map: what the CMU mean body shape is
// computed from (doppel-body-shape, host_body_shape_test).
#pragma once

#include <string>
#include <vector>

#include "io/joint_map.hpp"
#include "model/body_shape.hpp"

namespace doppel::io {

struct SubjectShape {
	std::string name;    // file name without .bvh
	double stature = 0;  // metres, at the joint map's scale
	model::BodyShape shape;
};

// Every *.bvh in dir, in name order. Only the hierarchy (rest pose) is used;
// the map's drop_first_frames is ignored. Throws InputError naming the file
// on a malformed BVH, a joint missing from the map, or an empty folder.
std::vector<SubjectShape> loadSubjectShapes(const std::string &dir, const JointMap &map);

} // namespace doppel::io
