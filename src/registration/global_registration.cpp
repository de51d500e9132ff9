#include "easyreg/registration/global_registration.hpp"
#include "easyreg/core/stats.hpp"

#include "easyreg/core/plane.hpp"
#include "pcl_convert.hpp"

#include <pcl/kdtree/kdtree_flann.h>

#include <Eigen/Eigenvalues>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <random>
#include <set>

namespace easyreg {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Curvature relative to the set's own median, squashed to [0, 1).
std::vector<double> relative_curvature(std::vector<double> k) {
    const double med = k.empty() ? 1.0 : std::max(median(k), 1e-9);
    for (double& x : k) x = x / (x + med);
    return k;
}

}  // namespace

struct GlobalRegistration::Impl {
    double overlap_with(const NearestNeighbors& scene, Aabb scene_box, const Pose& T_camera_model,
                        const GlobalRegistrationParams& params) const;

    FeatureCloud model;
    PointCloud refinement_source;  // an even subset of the thinned model
    std::size_t refinement_stride = 1;
    std::vector<double> model_relative_curvature;
    pcl::KdTreeFLANN<pcl::FPFHSignature33> model_descriptor_tree;
};

GlobalRegistration::GlobalRegistration(const PointCloud& model, GlobalRegistrationParams params)
    : params_(std::move(params)), impl_(std::make_unique<Impl>()) {
    if (model.size() < 10) throw std::invalid_argument("model has fewer than 10 points");
    if (!model.has_normals()) throw std::invalid_argument("model has no normals (use easyreg prepare)");
    const FeatureParams& fp = params_.model_features;
    FeatureCloud& m = impl_->model;
    m.cloud = voxel_downsample(model, fp.voxel_mm);  // outward normals kept
    {
        PointCloud tmp = m.cloud;  // curvature for importance weights, over the whole model
        estimate_normals_and_curvature(tmp, m.curvature, fp.normal_radius_mm, std::nullopt);
    }
    std::vector<char> is_keypoint(m.cloud.size(), 0);
    for (int i : sample_keypoints(m.cloud, m.curvature, fp)) is_keypoint[i] = 1;
    const Vec3 centre = bounding_box(m.cloud.points).center();
    for (const Vec3& dir : sphere_directions(params_.model_views)) {
        // What a camera looking along `dir` sees, described the way a scene is: the view is
        // the FPFH support, its keypoints are described.
        const std::vector<int> seen = visible_from(m.cloud, dir, 1.5 * fp.voxel_mm, 2.0 * fp.voxel_mm);
        if (seen.size() < 10) continue;
        PointCloud view;
        for (int i : seen) view.points.push_back(m.cloud.points[i]);
        std::vector<double> curv;
        estimate_normals_and_curvature(view, curv, fp.normal_radius_mm, Vec3(centre - 1e4 * dir));
        std::vector<int> described;
        for (std::size_t k = 0; k < seen.size(); ++k)
            if (is_keypoint[seen[k]]) described.push_back(static_cast<int>(k));
        if (described.empty()) continue;
        const auto desc = fpfh_descriptors(view, described, fp.fpfh_radius_mm);
        for (std::size_t k = 0; k < desc.size(); ++k) {
            if (!std::isfinite(desc[k][0])) continue;
            m.keypoints.push_back(seen[described[k]]);
            m.descriptors.push_back(desc[k]);
        }
    }
    if (m.keypoints.size() < 10) throw std::invalid_argument("model yields fewer than 10 descriptors");
    const std::size_t stride = std::max<std::size_t>(1, m.cloud.size() / std::max(1, params_.refinement_points));
    impl_->refinement_stride = stride;
    for (std::size_t i = 0; i < m.cloud.size(); i += stride) {
        impl_->refinement_source.points.push_back(m.cloud.points[i]);
        impl_->refinement_source.normals.push_back(m.cloud.normals[i]);
    }
    std::vector<double> model_k;
    for (int i : m.keypoints) model_k.push_back(m.curvature[i]);
    impl_->model_relative_curvature = relative_curvature(std::move(model_k));
    // Approximate search (FLANN's eps): a near-best descriptor is as good a vote as the best,
    // and exact search in 33 dimensions costs several times more.
    impl_->model_descriptor_tree.setEpsilon(params_.matching.search_epsilon);
    impl_->model_descriptor_tree.setInputCloud(detail::to_pcl_fpfh(m.descriptors));
}

GlobalRegistration::~GlobalRegistration() = default;
GlobalRegistration::GlobalRegistration(GlobalRegistration&&) noexcept = default;
GlobalRegistration& GlobalRegistration::operator=(GlobalRegistration&&) noexcept = default;

const FeatureCloud& GlobalRegistration::model_features() const { return impl_->model; }

// A scene descriptor's nearest model descriptors: what matching needs of the descriptor tree,
// kept per pooled scene keypoint so attempts that share keypoints search once.
struct GlobalRegistration::Knn {
    std::vector<int> idx;
    std::vector<float> d2;
    int found = 0;
};

struct GlobalRegistration::KnnSearch {
    const pcl::KdTreeFLANN<pcl::FPFHSignature33>& tree;
    int k;
    Knn operator()(const Fpfh& d) const {
        Knn r;
        r.idx.resize(k);
        r.d2.resize(k);
        pcl::FPFHSignature33 q;
        std::copy(d.begin(), d.end(), q.histogram);
        r.found = tree.nearestKSearch(q, k, r.idx, r.d2);
        return r;
    }
};

int GlobalRegistration::knn_count() const {
    const auto& mp = params_.matching;
    return std::max(mp.top_k, mp.ratio < 1.0 ? 2 : 1);
}

Correspondences GlobalRegistration::match(const FeatureCloud& scene) const {
    const KnnSearch search{impl_->model_descriptor_tree, knn_count()};
    std::vector<Knn> knn(scene.descriptors.size());
    const auto n = static_cast<std::ptrdiff_t>(knn.size());
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t s = 0; s < n; ++s) knn[s] = search(scene.descriptors[s]);
    std::vector<std::size_t> all(knn.size());
    std::iota(all.begin(), all.end(), 0);
    std::vector<const Knn*> of(knn.size());
    for (std::size_t s = 0; s < knn.size(); ++s) of[s] = &knn[s];
    return match_with(scene, all, of, params_.matching.max_correspondences);
}

Correspondences GlobalRegistration::match_with(const FeatureCloud& scene, const std::vector<std::size_t>& subset,
                                               const std::vector<const Knn*>& knn_of, int cap) const {
    const auto& mp = params_.matching;
    const FeatureCloud& model = impl_->model;
    Correspondences out;
    if (subset.empty()) return out;
    // Scene keypoints are numbered within the subset (s), as if it were the whole scene.
    pcl::KdTreeFLANN<pcl::FPFHSignature33> scene_tree;
    std::vector<double> scene_k;
    std::vector<Fpfh> subset_desc;
    for (std::size_t i : subset) {
        scene_k.push_back(scene.curvature[scene.keypoints[i]]);
        if (mp.mutual) subset_desc.push_back(scene.descriptors[i]);
    }
    scene_k = relative_curvature(std::move(scene_k));
    if (mp.mutual) scene_tree.setInputCloud(detail::to_pcl_fpfh(subset_desc));

    struct Candidate {
        int m, s;
        double dist;
    };
    std::vector<Candidate> cands;
    std::vector<int> idx1(1);
    std::vector<float> d21(1);
    for (int s = 0; s < static_cast<int>(subset.size()); ++s) {
        const Knn& nn = *knn_of[s];
        const int found = nn.found;
        const auto& idx = nn.idx;
        const auto& d2 = nn.d2;
        if (found == 0) continue;
        if (mp.ratio < 1.0 && found > 1 && std::sqrt(d2[0]) > mp.ratio * std::sqrt(d2[1])) continue;
        for (int j = 0; j < std::min(found, mp.top_k); ++j) {
            const double d = std::sqrt(d2[j]);
            if (d > mp.max_descriptor_distance) break;
            if (mp.mutual) {
                pcl::FPFHSignature33 q;
                std::copy(model.descriptors[idx[j]].begin(), model.descriptors[idx[j]].end(), q.histogram);
                if (scene_tree.nearestKSearch(q, 1, idx1, d21) == 0 || idx1[0] != s) continue;
            }
            cands.push_back({idx[j], s, d});
        }
    }
    if (cands.empty()) return out;
    // Similarity relative to this scene's typical match distance; importance from curvature.
    std::vector<double> dists;
    for (const auto& c : cands) dists.push_back(c.dist);
    const double d_med = std::max(median(std::move(dists)), 1e-9);
    std::vector<std::pair<double, std::size_t>> ranked;
    for (std::size_t c = 0; c < cands.size(); ++c) {
        const double sim = std::exp(-0.5 * std::pow(cands[c].dist / d_med, 2));
        const double importance = 0.5 + 0.5 * (impl_->model_relative_curvature[cands[c].m] + scene_k[cands[c].s]);
        ranked.emplace_back(sim * importance, c);
    }
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::set<std::pair<int, int>> seen;  // one model point may be described from several views
    for (const auto& [w, c] : ranked) {
        if (static_cast<int>(out.model.size()) >= cap) break;
        const auto& cd = cands[c];
        if (!seen.emplace(model.keypoints[cd.m], cd.s).second) continue;
        out.model.push_back(model.cloud.points[model.keypoints[cd.m]]);
        out.scene.push_back(scene.cloud.points[scene.keypoints[subset[cd.s]]]);
        out.weight.push_back(w);
        out.keypoints.emplace_back(cd.m, cd.s);
    }
    return out;
}

double GlobalRegistration::Impl::overlap_with(const NearestNeighbors& scene, Aabb box,
                                              const Pose& T_camera_model,
                                              const GlobalRegistrationParams& params) const {
    const auto& vp = params.validation;
    box.min.array() -= vp.surface_distance_mm;
    box.max.array() += vp.surface_distance_mm;
    // The model points the camera would see at this pose (facing it, not self-occluded),
    // within the region the scene covers.
    const PointCloud model_in_camera = transformed(model.cloud, T_camera_model);
    const Vec3 view_dir = bounding_box(model_in_camera.points).center().normalized();
    const double voxel = params.model_features.voxel_mm;
    int seen = 0, landed = 0;
    const double limit2 = vp.surface_distance_mm * vp.surface_distance_mm;
    for (int i : visible_from(model_in_camera, view_dir, 1.5 * voxel, 2.0 * voxel)) {
        const Vec3& p = model_in_camera.points[i];
        if ((p.array() < box.min.array()).any() || (p.array() > box.max.array()).any()) continue;
        ++seen;
        const NearestNeighbors::Hit hit = scene.nearest(p);
        if (hit.index >= 0 && hit.distance_sq_mm2 <= limit2) ++landed;
    }
    if (seen < vp.min_facing_points) return 0.0;
    return static_cast<double>(landed) / seen;
}

namespace {

void add_timings(StageTimings& a, const StageTimings& b) {
    a.normals_ms += b.normals_ms;
    a.descriptors_ms += b.descriptors_ms;
    a.matching_ms += b.matching_ms;
    a.clique_ms += b.clique_ms;
    a.rotation_ms += b.rotation_ms;
    a.translation_ms += b.translation_ms;
    a.refinement_ms += b.refinement_ms;
    a.validation_ms += b.validation_ms;
    a.symmetry_ms += b.symmetry_ms;
}

PointCloud without_dominant_plane(const PointCloud& scene, const SceneFilterParams& f) {
    if (!f.remove_dominant_plane) return scene;
    const auto plane = dominant_plane(scene.points, f.plane_threshold_mm);
    if (!plane || plane->inliers.size() < f.plane_min_share * static_cast<double>(scene.size())) return scene;
    std::vector<char> drop(scene.size(), 0);
    for (int i : plane->inliers) drop[i] = 1;
    PointCloud kept;
    for (std::size_t i = 0; i < scene.size(); ++i)
        if (!drop[i]) kept.points.push_back(scene.points[i]);
    return kept;
}

}  // namespace

double GlobalRegistration::scene_normal_radius_mm(const PointCloud& scene_camera) const {
    const double near_radius = params_.scene_features.normal_radius_mm;
    if (scene_camera.empty() || params_.far_range_mm <= params_.near_range_mm) return near_radius;
    std::vector<double> range;
    range.reserve(scene_camera.size());
    for (const Vec3& p : scene_camera.points) range.push_back(p.norm());
    const double s = std::clamp((median(std::move(range)) - params_.near_range_mm) /
                                    (params_.far_range_mm - params_.near_range_mm),
                                0.0, 1.0);
    return near_radius + s * (params_.far_normal_radius_mm - near_radius);
}

FeatureCloud GlobalRegistration::describe_scene(const PointCloud& scene_points, StageTimings* timings) const {
    const auto& sp = params_.scene_features;
    StageTimings local;
    StageTimings& t = timings ? *timings : local;
    auto t0 = Clock::now();
    const PointCloud filtered = without_dominant_plane(scene_points, params_.scene_filter);
    t.filter_ms = ms_since(t0);
    t0 = Clock::now();
    FeatureCloud all;
    all.cloud = voxel_downsample(filtered, sp.voxel_mm);
    estimate_normals_and_curvature(all.cloud, all.curvature, scene_normal_radius_mm(filtered), Vec3::Zero());
    t.normals_ms = ms_since(t0);
    t0 = Clock::now();
    FeatureParams pooled = sp;
    pooled.max_keypoints = sp.max_keypoints * std::max(1, params_.keypoint_pools);
    all.keypoints = sample_keypoints(all.cloud, all.curvature, pooled);
    if (!all.keypoints.empty()) all.descriptors = fpfh_descriptors(all.cloud, all.keypoints, sp.fpfh_radius_mm);
    t.descriptors_ms = ms_since(t0);
    return all;
}

// What every attempt on one scene shares: its thinned cloud with normals, keypoints and
// descriptors (computed once for all attempts), the polish target and the validation tree.
struct GlobalRegistration::SceneContext {
    FeatureCloud features;
    Aabb box;
    std::unique_ptr<IcpTarget> target;  ///< the polish's target; its tree also answers validation
    std::vector<std::optional<Knn>> knn;  ///< per pooled keypoint, searched when first needed
};

namespace {

/// A valid pose found so far: how many independent finds (attempts, or earlier frames' poses,
/// each found by an attempt) landed on it, and which earlier pose it was polished from (-1: none).
struct Candidate {
    GlobalResult result;
    int earlier = -1;
    int finds = 1;
};

}  // namespace

double GlobalRegistration::search_descriptors(SceneContext& ctx, int first, int last) const {
    const auto t0 = Clock::now();
    std::vector<std::size_t> todo;
    for (int k = first; k < last; ++k)
        for (std::size_t i : attempt_keypoints(ctx, k))
            if (!ctx.knn[i]) {
                ctx.knn[i].emplace();  // claimed, so a keypoint two attempts share is searched once
                todo.push_back(i);
            }
    const KnnSearch search{impl_->model_descriptor_tree, knn_count()};
    const auto n = static_cast<std::ptrdiff_t>(todo.size());
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t j = 0; j < n; ++j) *ctx.knn[todo[j]] = search(ctx.features.descriptors[todo[j]]);
    return ms_since(t0) / std::max(1, last - first);
}

GlobalResult GlobalRegistration::register_scene(const PointCloud& scene_points,
                                                const std::vector<Pose>& earlier_T_camera_model) const {
    const auto t_start = Clock::now();
    GlobalResult out;
    StageTimings sum;  // every attempt's time counts
    SceneContext ctx;
    FeatureCloud& all = ctx.features;
    all = describe_scene(scene_points, &sum);
    std::vector<Candidate> valid;  // every distinct valid pose so far
    auto finish = [&](GlobalResult r) {
        sum.symmetry_ms = r.timings.symmetry_ms;  // spent on the chosen result after the attempts
        sum.total_ms = ms_since(t_start);
        r.timings = sum;
        for (const auto& v : valid) r.valid_poses.push_back({v.result.T_camera_model, v.result.overlap, v.earlier});
        return r;
    };
    const int pools = std::max(1, params_.keypoint_pools);
    if (static_cast<int>(all.keypoints.size()) < 10 * pools) {
        out.reason = "the region has too few points for features (" + std::to_string(all.cloud.size()) +
                     " after thinning)";
        return finish(std::move(out));
    }
    ctx.box = bounding_box(all.cloud.points);
    ctx.target = std::make_unique<IcpTarget>(all.cloud);

    // Attempts on different keypoint subsets (each still a curvature-weighted sample). A valid
    // pose is confirmed by a second attempt, or an earlier frame's pose, that finds it again
    // (within agreement_mm / agreement_deg: the better of the two is the answer), unless another
    // valid pose explains the scene clearly better; two valid poses that disagree are resolved by
    // clearly better overlap, or reported as ambiguous.
    const Vec3 centre = bounding_box(impl_->model.cloud.points).center();
    const double margin = params_.validation.ambiguity_margin;
    auto agree = [&](const Pose& a, const Pose& b) {
        const PoseError e = pose_error(a, b, centre);
        return e.rotation_deg <= params_.agreement_deg && e.translation_mm <= params_.agreement_mm;
    };
    auto clearly_beaten = [&](const GlobalResult& r) {
        return std::any_of(valid.begin(), valid.end(), [&](const Candidate& v) {
            return v.result.overlap > r.overlap + margin && !agree(v.result.T_camera_model, r.T_camera_model);
        });
    };
    // Adds a find; returns the candidate it confirms, if any.
    auto add_find = [&](GlobalResult r, int earlier) -> const Candidate* {
        const auto same = std::find_if(valid.begin(), valid.end(), [&](const Candidate& v) {
            return agree(v.result.T_camera_model, r.T_camera_model);
        });
        if (same == valid.end()) {
            valid.push_back({std::move(r), earlier, 1});
            return nullptr;
        }
        ++same->finds;
        if (r.overlap > same->result.overlap) {
            same->result = std::move(r);
            same->earlier = earlier;
        }
        return clearly_beaten(same->result) ? nullptr : &*same;  // else another pose may yet be confirmed
    };
    auto confirmed = [&](const Candidate& c, int attempts) {
        GlobalResult agreed = c.result;
        agreed.attempts = attempts;
        agreed.confirmed = true;
        if (params_.check_symmetry) check_symmetric_poses(ctx, agreed);
        return finish(std::move(agreed));
    };
    if (params_.require_confirmation) {
        // Earlier poses are distinct where they were found, each by its own attempt: two that
        // polish onto one pose here are two finds of it.
        for (std::size_t e = 0; e < earlier_T_camera_model.size(); ++e) {
            GlobalResult r = revalidate(ctx, earlier_T_camera_model[e]);
            add_timings(sum, r.timings);
            if (r.valid) (void)add_find(std::move(r), static_cast<int>(e));
        }
        for (const Candidate& c : valid)  // judged once all are in: a later one may beat it
            if (c.finds > 1 && !clearly_beaten(c.result)) return confirmed(c, 0);
    }
    GlobalResult best_invalid;
    ctx.knn.resize(all.keypoints.size());
    // Attempts run two at a time, one per core, and are then taken in order exactly as one at
    // a time would take them: the answer does not depend on the threads (a pair's second
    // attempt is wasted when the first decides).
    const int max_attempts = std::max(1, params_.max_attempts);
    std::vector<GlobalResult> batch;
    for (int k = 0; k < max_attempts; ++k) {
        if (k % 2 == 0) {
            const int last = std::min(k + 2, max_attempts);
            const double knn_ms = search_descriptors(ctx, k, last);
            batch.assign(static_cast<std::size_t>(last - k), GlobalResult{});
#pragma omp parallel for num_threads(2) schedule(static, 1)
            for (int b = 0; b < last - k; ++b) batch[b] = attempt(ctx, k + b, knn_ms);
        }
        GlobalResult r = std::move(batch[k % 2]);
        add_timings(sum, r.timings);
        if (!r.valid) {
            if (r.overlap >= best_invalid.overlap || best_invalid.reason.empty()) best_invalid = std::move(r);
            best_invalid.attempts = k + 1;
            continue;
        }
        if (!params_.require_confirmation) {
            valid.push_back({r, -1, 1});
            r.attempts = k + 1;
            if (params_.check_symmetry) check_symmetric_poses(ctx, r);
            return finish(std::move(r));
        }
        if (const Candidate* agreed = add_find(std::move(r), -1)) return confirmed(*agreed, k + 1);
    }
    if (valid.empty()) {
        // A pose the solver accepted but the scene did not may be a symmetric flip of the
        // right one: the symmetric alternatives are tried, and one that validates (clearly
        // better, not ambiguous) is the answer.
        if (params_.check_symmetry && best_invalid.clique_size > 0 && best_invalid.overlap > 0.3) {
            GlobalResult r = best_invalid;
            const double before = r.overlap;
            r.valid = true;  // provisionally, so an ambiguous flip is reported as such
            check_symmetric_poses(ctx, r);
            if (r.valid && r.overlap > before && r.overlap >= params_.validation.min_overlap) {
                r.reason.clear();
                valid.push_back({r, -1, 1});
                return finish(std::move(r));
            }
        }
        return finish(std::move(best_invalid));
    }
    std::sort(valid.begin(), valid.end(),
              [](const auto& a, const auto& b) { return a.result.overlap > b.result.overlap; });
    GlobalResult chosen = valid.front().result;
    chosen.attempts = max_attempts;
    if (valid.size() > 1 && valid[0].result.overlap - valid[1].result.overlap < margin) {
        chosen.valid = false;
        chosen.reason = "ambiguous: different poses explain the scene about equally well (overlap " +
                        std::to_string(valid[0].result.overlap).substr(0, 4) + " vs " +
                        std::to_string(valid[1].result.overlap).substr(0, 4) + "); a symmetric view? mark a tighter region";
    }
    if (chosen.valid && params_.check_symmetry) check_symmetric_poses(ctx, chosen);
    return finish(std::move(chosen));
}

IcpResult GlobalRegistration::polish(const SceneContext& ctx, const Pose& T_camera_model,
                                     const IcpParams& icp_params) const {
    // Only the model surface the camera sees at this pose: hidden surfaces that face the camera
    // (the inside of a skull) would pull the polish onto the visible ones.
    const PointCloud& src = impl_->refinement_source;
    const PointCloud in_camera = transformed(src, T_camera_model);
    const double voxel = params_.model_features.voxel_mm;
    PointCloud visible;
    for (int i : visible_from(in_camera, bounding_box(in_camera.points).center().normalized(),
                              1.5 * voxel * std::sqrt(static_cast<double>(impl_->refinement_stride)),
                              2.0 * voxel)) {
        visible.points.push_back(src.points[i]);
        visible.normals.push_back(src.normals[i]);
    }
    return icp(*ctx.target, visible, T_camera_model, icp_params);
}

void GlobalRegistration::check_symmetric_poses(const SceneContext& ctx, GlobalResult& r) const {
    // Anatomy is often nearly symmetric (a vertebra left-right and top-bottom, a tibia about
    // its shaft): the pose turned 180 degrees about a principal axis of the visible model can
    // fit a partial view almost as well. Try each; adopt one that is clearly better, and call
    // the result ambiguous when one is about as good.
    const auto t0 = Clock::now();
    const PointCloud in_camera = transformed(impl_->refinement_source, r.T_camera_model);
    const Vec3 c = bounding_box(in_camera.points).center();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : in_camera.points) cov += (p - c) * (p - c).transpose();
    const Eigen::Matrix3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
    const double margin = params_.validation.ambiguity_margin;
    IcpParams scoring = params_.refinement;
    scoring.max_iterations = params_.symmetry_polish_iterations;
    struct Flipped {
        Pose T_camera_model;
        double rmse_mm = 0.0, overlap = 0.0;
    };
    auto try_flip = [&](int axis, const Pose& T_camera_model) {
        Pose flip = Pose::Identity();
        flip.linear() = Eigen::AngleAxisd(M_PI, axes.col(axis)).toRotationMatrix();
        flip.translation() = c - flip.linear() * c;
        const IcpResult icp = polish(ctx, flip * T_camera_model, scoring);
        return Flipped{icp.T_target_source, icp.rmse_mm,
                       impl_->overlap_with(ctx.target->neighbors(), ctx.box, icp.T_target_source, params_)};
    };
    // The three flips of the first pose in parallel; taken in axis order as one at a time
    // would, so a flip adopted early makes the later ones be redone from the adopted pose.
    std::array<Flipped, 3> flipped;
    const Pose first = r.T_camera_model;
#pragma omp parallel for num_threads(2) schedule(dynamic, 1)
    for (int a = 0; a < 3; ++a) flipped[a] = try_flip(a, first);
    double runner_up = 0.0;
    bool adopted = false;
    for (int a = 0; a < 3; ++a) {
        const Flipped f = adopted ? try_flip(a, r.T_camera_model) : flipped[a];
        if (f.overlap > r.overlap + margin) {  // clearly better: the first answer was the flip
            r.T_camera_model = f.T_camera_model;
            r.rmse_mm = f.rmse_mm;
            runner_up = r.overlap;
            r.overlap = f.overlap;
            adopted = true;
        } else {
            runner_up = std::max(runner_up, f.overlap);
        }
    }
    r.symmetric_overlap = runner_up;
    r.timings.symmetry_ms += ms_since(t0);
    if (r.valid && runner_up > r.overlap - margin) {
        r.valid = false;
        r.reason = "ambiguous: the pose turned 180 degrees about a symmetry axis explains the view about as well "
                   "(overlap " + std::to_string(r.overlap).substr(0, 4) + " vs " + std::to_string(runner_up).substr(0, 4) +
                   "); mark a region with more distinctive anatomy";
    }
}

std::vector<std::size_t> GlobalRegistration::attempt_keypoints(const SceneContext& ctx, int attempt_index) const {
    // A random subset of the scene's weighted sample (itself curvature-weighted),
    // max_keypoints of them but at most 3/4 of what the scene offers, so attempts differ even
    // on a small view.
    const std::size_t available = ctx.features.keypoints.size();
    const std::size_t take = std::min<std::size_t>(
        static_cast<std::size_t>(params_.scene_features.max_keypoints),
        std::max<std::size_t>(10, (3 * available) / 4));
    std::vector<std::size_t> order(available);
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(params_.scene_features.seed * 1000003ull + static_cast<std::uint64_t>(attempt_index));
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(std::min(take, available));
    std::sort(order.begin(), order.end());
    return order;
}

GlobalResult GlobalRegistration::attempt(const SceneContext& ctx, int attempt_index, double knn_ms) const {
    const auto t_start = Clock::now();
    GlobalResult r;
    auto finish = [&](std::string reason) {
        r.reason = std::move(reason);
        r.timings.total_ms = ms_since(t_start);
        return r;
    };
    const std::vector<std::size_t> subset = attempt_keypoints(ctx, attempt_index);
    std::vector<const Knn*> knn;
    for (std::size_t i : subset) knn.push_back(&*ctx.knn[i]);  // searched before the attempt ran
    const auto t0 = Clock::now();
    // Some attempts keep only the strongest matches: where the weaker ones form a wrong clique
    // (the lumbar spine's repeated vertebrae), those attempts still find the right one.
    const MatchingParams& mp = params_.matching;
    const bool narrow = mp.narrow_every > 0 && attempt_index % mp.narrow_every == mp.narrow_every - 1;
    const int cap = narrow ? mp.narrow_correspondences : mp.max_correspondences;
    const Correspondences c = match_with(ctx.features, subset, knn, cap);
    r.timings.matching_ms = ms_since(t0) + knn_ms;
    r.correspondences = static_cast<int>(c.model.size());

    const TlsSolution sol = solve_tls(c.model, c.scene, c.weight, params_.solver);
    r.timings.clique_ms = sol.timings.graph_ms + sol.timings.clique_ms;
    r.timings.rotation_ms = sol.timings.rotation_ms;
    r.timings.translation_ms = sol.timings.scale_ms + sol.timings.translation_ms;
    r.T_camera_model = r.T_camera_model_coarse = sol.T_dst_src;
    r.scale = sol.scale;
    r.clique_size = static_cast<int>(sol.clique.size());
    r.inliers = static_cast<int>(sol.inliers.size());
    for (int i : sol.inliers) r.inlier_pairs.push_back(c.keypoints[i]);
    if (!sol.valid) return finish(sol.reason);

    polish_and_score(ctx, r);
    if (r.overlap < params_.validation.min_overlap)
        return finish("the pose does not explain the scene: " + std::to_string(static_cast<int>(100 * r.overlap)) +
                      " % of camera-facing model points land on it (need " +
                      std::to_string(static_cast<int>(100 * params_.validation.min_overlap)) + " %)");
    r.valid = true;
    r.timings.total_ms = ms_since(t_start);
    return r;
}

void GlobalRegistration::polish_and_score(const SceneContext& ctx, GlobalResult& r) const {
    if (params_.refine) {
        const auto t0 = Clock::now();
        const IcpResult icp = polish(ctx, r.T_camera_model_coarse, params_.refinement);
        r.T_camera_model = icp.T_target_source;
        r.rmse_mm = icp.rmse_mm;
        r.timings.refinement_ms = ms_since(t0);
    }
    const auto t0 = Clock::now();
    r.overlap = impl_->overlap_with(ctx.target->neighbors(), ctx.box, r.T_camera_model, params_);
    r.timings.validation_ms = ms_since(t0);
}

GlobalResult GlobalRegistration::revalidate(const SceneContext& ctx, const Pose& T_camera_model) const {
    const auto t0 = Clock::now();
    GlobalResult r;
    r.T_camera_model = r.T_camera_model_coarse = T_camera_model;
    polish_and_score(ctx, r);
    r.valid = r.overlap >= params_.validation.min_overlap;
    r.timings.total_ms = ms_since(t0);
    return r;
}

}  // namespace easyreg
