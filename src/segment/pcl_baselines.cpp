// PCL's pipelines as peers for evaluation and benchmarks. The only file of the module that includes
// PCL's segmentation headers (they compile slowly).
#include "unstack/segment/pcl_baselines.hpp"

#include <pcl/features/integral_image_normal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace unstack {

namespace {

using PointT = pcl::PointXYZRGBA;

pcl::PointCloud<PointT>::Ptr to_pcl(const Cloud& cloud, const RgbImage& rgb) {
  auto out = std::make_shared<pcl::PointCloud<PointT>>();
  out->width = static_cast<std::uint32_t>(cloud.width());
  out->height = static_cast<std::uint32_t>(cloud.height());
  out->is_dense = false;
  out->points.resize(cloud.size());
  const bool colour = rgb.size() == cloud.size();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.data()[i];
    PointT& q = out->points[i];
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    if (colour) {
      q.r = rgb.data()[i].r;
      q.g = rgb.data()[i].g;
      q.b = rgb.data()[i].b;
    }
    q.a = 255;
  }
  return out;
}

}  // namespace

LabelImage pcl_planes_connected_components(const Cloud& cloud, const RgbImage& rgb,
                                           std::size_t min_cluster) {
  const auto pc = to_pcl(cloud, rgb);
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  pcl::IntegralImageNormalEstimation<PointT, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(0.02f);
  ne.setNormalSmoothingSize(20.0f);
  ne.setInputCloud(pc);
  ne.compute(*normals);

  pcl::OrganizedMultiPlaneSegmentation<PointT, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(10000);
  mps.setAngularThreshold(0.017453 * 3.0);
  mps.setDistanceThreshold(0.02);
  mps.setInputNormals(normals);
  mps.setInputCloud(pc);
  std::vector<pcl::PlanarRegion<PointT>, Eigen::aligned_allocator<pcl::PlanarRegion<PointT>>>
      regions;
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers;
  auto labels = std::make_shared<pcl::PointCloud<pcl::Label>>();
  std::vector<pcl::PointIndices> label_indices, boundary_indices;
  mps.segmentAndRefine(regions, coefficients, inliers, labels, label_indices, boundary_indices);

  std::vector<std::uint16_t> out(cloud.size(), 0);
  std::uint16_t next = 1;
  for (const auto& in : inliers) {
    for (int i : in.indices) out[static_cast<std::size_t>(i)] = next;
    ++next;
  }
  // PCL 1.13's "exclude labels" are in fact the labels the comparator may join
  // (../shared/docs/KINECT.md): pass the non-plane labels.
  auto joinable = std::make_shared<std::set<std::uint32_t>>();
  for (std::size_t i = 0; i < label_indices.size(); ++i) {
    if (label_indices[i].indices.size() <= 10000) joinable->insert(static_cast<std::uint32_t>(i));
  }
  if (labels->size() == pc->size()) {
    auto comparator = std::make_shared<pcl::EuclideanClusterComparator<PointT, pcl::Label>>();
    comparator->setInputCloud(pc);
    comparator->setLabels(labels);
    comparator->setExcludeLabels(joinable);
    comparator->setDistanceThreshold(0.01f, false);
    pcl::PointCloud<pcl::Label> cluster_labels;  // fresh each call: segment() does not clear
    std::vector<pcl::PointIndices> clusters;
    pcl::OrganizedConnectedComponentSegmentation<PointT, pcl::Label> occ(comparator);
    occ.setInputCloud(pc);
    occ.segment(cluster_labels, clusters);
    for (const auto& c : clusters) {
      if (c.indices.size() < min_cluster || next == 65535) continue;
      for (int i : c.indices) {
        if (out[static_cast<std::size_t>(i)] == 0) out[static_cast<std::size_t>(i)] = next;
      }
      ++next;
    }
  }
  return LabelImage(cloud.width(), cloud.height(), std::move(out));
}

LabelImage pcl_supervoxel_lccp(const Cloud& cloud, const RgbImage& rgb) {
  const auto organised = to_pcl(cloud, rgb);
  auto dense = std::make_shared<pcl::PointCloud<PointT>>();
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < organised->size(); ++i) {
    if (std::isfinite(organised->points[i].z)) {
      dense->points.push_back(organised->points[i]);
      index.push_back(i);
    }
  }
  dense->width = static_cast<std::uint32_t>(dense->points.size());
  dense->height = 1;
  dense->is_dense = true;
  std::vector<std::uint16_t> out(cloud.size(), 0);
  if (dense->empty()) return LabelImage(cloud.width(), cloud.height(), std::move(out));

  const float voxel = 0.0075f, seed = 0.03f;
  pcl::SupervoxelClustering<PointT> super(voxel, seed);  // fresh per frame (octree not reset)
  super.setUseSingleCameraTransform(false);
  super.setInputCloud(dense);
  super.setColorImportance(0.0f);
  super.setSpatialImportance(1.0f);
  super.setNormalImportance(4.0f);
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> clusters;
  super.extract(clusters);
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);

  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(10.0f);
  lccp.setSanityCheck(true);
  lccp.setSmoothnessCheck(true, voxel, seed, 0.1f);
  lccp.setKFactor(1);
  lccp.setInputSupervoxels(clusters, adjacency);
  lccp.setMinSegmentSize(0);
  lccp.segment();
  const auto labelled = super.getLabeledCloud();
  lccp.relabelCloud(*labelled);
  if (labelled->size() != index.size()) {
    return LabelImage(cloud.width(), cloud.height(), std::move(out));
  }
  // Segment labels are arbitrary 32-bit numbers: compact them to 1..65535.
  std::map<std::uint32_t, std::uint16_t> compact;
  for (std::size_t k = 0; k < index.size(); ++k) {
    const std::uint32_t l = labelled->points[k].label;
    if (l == 0) continue;
    auto [it, fresh] = compact.try_emplace(l, static_cast<std::uint16_t>(0));
    if (fresh)
      it->second = static_cast<std::uint16_t>(std::min<std::size_t>(compact.size(), 65535));
    out[index[k]] = it->second;
  }
  return LabelImage(cloud.width(), cloud.height(), std::move(out));
}

}  // namespace unstack
