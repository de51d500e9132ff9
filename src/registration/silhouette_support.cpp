#include "easyreg/registration/silhouette_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "easyreg/core/model_box_crop.hpp"
#include "easyreg/registration/icp.hpp"

namespace easyreg {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::infinity();

/// The model's silhouette on a grid over the image plane z = 1 (x/z, y/z), with the depth of
/// its nearest surface per cell. The plane z = 1 stands for any camera's rays, whatever its
/// distortion, since the model and the scene are both camera-frame points.
class SilhouetteGrid {
public:
    SilhouetteGrid(const std::vector<Vec3>& model_camera, double cell) : cell_(cell) {
        double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
        for (const auto& p : model_camera) {
            if (p.z() <= 0) continue;
            x0 = std::min(x0, p.x() / p.z()), x1 = std::max(x1, p.x() / p.z());
            y0 = std::min(y0, p.y() / p.z()), y1 = std::max(y1, p.y() / p.z());
        }
        if (x1 < x0) return;
        // A model filling the whole view from a few centimetres would need a huge grid; past
        // this the cells grow instead.
        const double span = std::max(x1 - x0, y1 - y0);
        cell_ = std::max(cell_, span / kMaxCells);
        x0_ = x0 - 2 * cell_, y0_ = y0 - 2 * cell_;
        w_ = static_cast<int>(std::ceil((x1 - x0_) / cell_)) + 3;
        h_ = static_cast<int>(std::ceil((y1 - y0_) / cell_)) + 3;
        std::vector<float> front(static_cast<std::size_t>(w_) * h_, kEmpty);
        for (const auto& p : model_camera)
            if (const auto c = cell_of(p)) front[*c] = std::min(front[*c], static_cast<float>(p.z()));
        front_ = close(front);
    }
    /// The depth (mm) of the model's nearest surface on `p`'s ray; nullopt outside the silhouette.
    [[nodiscard]] std::optional<float> front_depth(const Vec3& p) const {
        const auto c = cell_of(p);
        if (!c || front_[*c] == kEmpty) return std::nullopt;
        return front_[*c];
    }

private:
    static constexpr double kMaxCells = 256;
    [[nodiscard]] std::optional<std::size_t> cell_of(const Vec3& p) const {
        if (p.z() <= 0 || w_ == 0) return std::nullopt;
        const int u = static_cast<int>(std::floor((p.x() / p.z() - x0_) / cell_));
        const int v = static_cast<int>(std::floor((p.y() / p.z() - y0_) / cell_));
        if (u < 0 || v < 0 || u >= w_ || v >= h_) return std::nullopt;
        return static_cast<std::size_t>(v) * w_ + u;
    }
    /// Grow by one cell (a filled cell takes its neighbours' nearest depth), then shrink by one
    /// (a cell stays only if all its neighbours are set): the gaps between samples fill without
    /// the outline growing onto the table beside the model.
    [[nodiscard]] std::vector<float> close(const std::vector<float>& in) const {
        std::vector<float> grown(in.size(), kEmpty), out(in.size(), kEmpty);
        for (int v = 1; v + 1 < h_; ++v)
            for (int u = 1; u + 1 < w_; ++u) {
                float z = kEmpty;
                for (int dv = -1; dv <= 1; ++dv)
                    for (int du = -1; du <= 1; ++du) z = std::min(z, in[(v + dv) * w_ + u + du]);
                grown[v * w_ + u] = in[v * w_ + u] != kEmpty ? in[v * w_ + u] : z;
            }
        for (int v = 1; v + 1 < h_; ++v)
            for (int u = 1; u + 1 < w_; ++u) {
                bool all = true;
                for (int dv = -1; dv <= 1 && all; ++dv)
                    for (int du = -1; du <= 1 && all; ++du) all = grown[(v + dv) * w_ + u + du] != kEmpty;
                if (all) out[v * w_ + u] = grown[v * w_ + u];
            }
        return out;
    }
    double cell_, x0_ = 0, y0_ = 0;
    int w_ = 0, h_ = 0;
    std::vector<float> front_;
};

}  // namespace

SilhouetteSupport silhouette_support(const IcpTarget& model, const Aabb& model_box, const PointCloud& scene_camera,
                                     const Pose& T_camera_model, const SilhouetteSupportParams& params) {
    SilhouetteSupport out;
    const auto& pts = model.cloud().points;
    const auto& normals = model.cloud().normals;
    if (pts.empty() || scene_camera.empty()) return out;
    std::vector<Vec3> model_camera(pts.size());
    double depth_sum = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        model_camera[i] = T_camera_model * pts[i];
        depth_sum += std::max(model_camera[i].z(), 1.0);
    }
    const double depth = depth_sum / static_cast<double>(pts.size());
    const SilhouetteGrid grid(model_camera, params.cell_spacings * model.spacing_mm() / depth);
    const Pose T_model_camera = T_camera_model.inverse();
    // On the surface, not on a sample: between samples a spacing apart the nearest one can be
    // further than the tolerance (the skull's ~5 mm spacing) while the surface is not.
    const double reach = params.inlier_mm + model.spacing_mm();
    for (const auto& p : scene_camera.points) {
        const auto front = grid.front_depth(p);
        if (!front) continue;
        const Vec3 m = T_model_camera * p;
        if (!inside_model_box(m, model_box, params.box_margin_mm)) {
            if (p.z() < *front) continue;  // in front of the model beyond its box: an occluder
            ++out.covered;                 // seen through where the model should be
            continue;
        }
        ++out.covered;
        const auto hit = model.neighbors().nearest(m);
        // An IcpTarget always has normals (PCA-estimated when the cloud came without).
        if (hit.index < 0 || hit.distance_sq_mm2 > reach * reach) continue;
        const auto i = static_cast<std::size_t>(hit.index);
        out.on_model += std::abs(normals[i].dot(m - pts[i])) <= params.inlier_mm ? 1 : 0;
    }
    return out;
}

}  // namespace easyreg
