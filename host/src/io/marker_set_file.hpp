// io/marker_set_file.hpp - load a "doppel-markerset" JSON file (for example
// data/markersets/booth13.json, shared with the box) into a solve::MarkerSet.
#pragma once

#include <string>

#include "solve/marker_set.hpp"

namespace doppel::io {

// Throws InputError "SOURCE: FIELD: PROBLEM" for malformed files: wrong
// format/version, unknown segment names, duplicate labels or wire ids,
// wire ids outside 0..254, clusters with fewer than 3 markers, markers of an
// unknown cluster, coordinates beyond 2 m, a human_segments list that is not
// the human model's, placement ranges outside 0..0.3 m, above_vertex_m
// (0..0.1 m) on a cluster that is not on the head.
solve::MarkerSet parseMarkerSet(const std::string &text, const std::string &source);
solve::MarkerSet loadMarkerSet(const std::string &path);

} // namespace doppel::io
