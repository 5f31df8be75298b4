#include "solve/marker_set.hpp"

namespace doppel::solve {

std::optional<int> MarkerSet::findLabel(const std::string &label) const
{
	for (size_t i = 0; i < markers.size(); ++i)
		if (markers[i].label == label)
			return static_cast<int>(i);
	return std::nullopt;
}

std::optional<int> MarkerSet::findWireId(int wireId) const
{
	for (size_t i = 0; i < markers.size(); ++i)
		if (markers[i].wireId == wireId)
			return static_cast<int>(i);
	return std::nullopt;
}

std::optional<int> MarkerSet::findCluster(const std::string &n) const
{
	for (size_t i = 0; i < clusters.size(); ++i)
		if (clusters[i].name == n)
			return static_cast<int>(i);
	return std::nullopt;
}

std::optional<int> MarkerSet::singleMarkerOn(int segment) const
{
	for (size_t i = 0; i < markers.size(); ++i)
		if (markers[i].cluster < 0 && markers[i].segment == segment)
			return static_cast<int>(i);
	return std::nullopt;
}

std::optional<int> MarkerSet::clusterOn(int segment) const
{
	for (size_t i = 0; i < clusters.size(); ++i)
		if (clusters[i].segment == segment)
			return static_cast<int>(i);
	return std::nullopt;
}

void MarkerSet::setClusterOrigin(int cluster, const Vec3 &origin)
{
	Cluster &c = clusters[static_cast<size_t>(cluster)];
	c.originInSegment = origin;
	for (int mi : c.markers)
		markers[static_cast<size_t>(mi)].offsetInSegment = origin + markers[static_cast<size_t>(mi)].inCluster;
}

MarkerSet placedOnBody(const MarkerSet &set, const model::Skeleton &skeleton)
{
	MarkerSet out = set;
	for (size_t i = 0; i < out.clusters.size(); ++i) {
		const Cluster &c = out.clusters[i];
		if (c.aboveVertex < 0.0 || c.segment < 0 || c.segment >= model::kSegmentCount)
			continue;
		const Vec3 vertex = skeleton.tip[static_cast<size_t>(c.segment)];
		out.setClusterOrigin(static_cast<int>(i), Vec3(c.originInSegment.x, vertex.y + c.aboveVertex,
								 c.originInSegment.z));
	}
	return out;
}

} // namespace doppel::solve
