#include "easyreg/view/overlay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "easyreg/core/frame_cloud.hpp"

namespace easyreg::view {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const cv::Scalar kRegionColour(60, 220, 255);  // cyan: images are drawn in RGB order

cv::Scalar scalar(const Rgb& c) { return cv::Scalar(c.r, c.g, c.b); }

RgbImage from_mat(const cv::Mat& rgb) {
    RgbImage out;
    out.width = rgb.cols;
    out.height = rgb.rows;
    out.pixels.assign(rgb.datastart, rgb.dataend);
    return out;
}

cv::Mat as_mat(const RgbImage& image) {
    return cv::Mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.pixels.data()));
}

/// The active brightness mapped to 0–255 between its 2nd and 98th percentiles, square-rooted:
/// AHAT's brightness spans orders of magnitude, and skin sits in the dark part.
cv::Mat stretched_brightness(const Frame& f) {
    std::vector<std::uint16_t> sample;
    sample.reserve(f.pixel_count() / 7 + 1);
    for (std::size_t i = 0; i < f.pixel_count(); i += 7)
        if (f.active_brightness[i] > 0) sample.push_back(f.active_brightness[i]);
    double lo = 0, hi = 1;
    if (!sample.empty()) {
        auto at = [&](double q) {
            auto it = sample.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(sample.size() - 1));
            std::nth_element(sample.begin(), it, sample.end());
            return static_cast<double>(*it);
        };
        lo = at(0.02);
        hi = std::max(lo + 1.0, at(0.98));
    }
    // A table over the stretched range: the web view draws ~10 of these a second beside tracking.
    constexpr int kSteps = 1024;
    std::array<std::uint8_t, kSteps + 1> lut{};
    for (int i = 0; i <= kSteps; ++i) lut[i] = static_cast<std::uint8_t>(std::lround(255.0 * std::sqrt(static_cast<double>(i) / kSteps)));
    const double to_step = kSteps / (hi - lo);
    cv::Mat gray(f.height, f.width, CV_8UC1);
    auto* out = gray.ptr<std::uint8_t>(0);
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
        const double x = (f.active_brightness[i] - lo) * to_step;
        out[i] = lut[static_cast<std::size_t>(std::clamp(x, 0.0, static_cast<double>(kSteps)))];
    }
    cv::Mat rgb;
    cv::cvtColor(gray, rgb, cv::COLOR_GRAY2RGB);
    return rgb;
}

/// The user's region in this frame's camera frame (a world region moves with the head).
Region region_in_camera(const SceneView& view) {
    if (view.region_frame == RegionFrame::world && view.frame->T_world_rig)
        return transform_region(view.region, (*view.frame->T_world_rig * view.T_rig_camera).inverse());
    return view.region;
}

cv::Point to_cv(const Pixel& p) { return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))}; }

void outline_region(cv::Mat& image, const SceneView& view) {
    const Region r = region_in_camera(view);
    const CameraModel& cam = *view.camera;
    if (const auto* s = std::get_if<SphereRegion>(&r)) {
        const auto c = cam.project(s->center_mm);
        if (!c) return;
        // The sphere's silhouette radius: a point on the sphere across the viewing ray.
        const Vec3 across = s->center_mm.cross(Vec3::UnitY()).normalized();
        const auto e = cam.project(s->center_mm + s->radius_mm * across);
        const int radius = e ? static_cast<int>(std::lround((*e - *c).norm())) : 0;
        cv::circle(image, to_cv(*c), std::max(radius, 2), kRegionColour, 2, cv::LINE_AA);
        cv::drawMarker(image, to_cv(*c), kRegionColour, cv::MARKER_CROSS, 12, 1);
    } else if (const auto* b = std::get_if<BoxRegion>(&r)) {
        std::vector<std::optional<Pixel>> corner;
        for (int k = 0; k < 8; ++k) {
            const Vec3 local((k & 1 ? 1 : -1) * b->half_extent_mm.x(), (k & 2 ? 1 : -1) * b->half_extent_mm.y(),
                             (k & 4 ? 1 : -1) * b->half_extent_mm.z());
            corner.push_back(cam.project(b->T_frame_box * local));
        }
        for (int a = 0; a < 8; ++a)
            for (int bit : {1, 2, 4})
                if (!(a & bit) && corner[a] && corner[a | bit])
                    cv::line(image, to_cv(*corner[a]), to_cv(*corner[a | bit]), kRegionColour, 2, cv::LINE_AA);
    }
}

/// How far the measured surface around pixel (u, v) is from the model point `q` (camera frame)
/// with normal `n`: the surface point is the window's median (corrected) range within 15 mm of
/// q's on the pixel's ray, so the noise of one pixel and the background behind a silhouette do
/// not count, and the distance is taken along the normal (point to plane, as ICP measures it),
/// so the pixel's offset from q along the surface does not count either. With fewer than 5
/// such ranges: the nearest range's difference (something else is in front; NaN: no depth).
double residual_near(const SceneView& view, int u, int v, const Vec3& q, const std::optional<Vec3>& n) {
    const double range_mm = q.norm();
    const Frame& f = *view.frame;
    std::array<double, 25> near{};
    std::size_t count = 0;
    double nearest = std::numeric_limits<double>::quiet_NaN();
    for (int y = std::max(0, v - 2); y <= std::min(f.height - 1, v + 2); ++y)
        for (int x = std::max(0, u - 2); x <= std::min(f.width - 1, u + 2); ++x) {
            const auto d = f.depth_at(x, y);
            const auto ray = view.camera->ray(x, y);
            if (!is_valid_depth(d) || !ray) continue;
            Vec3 s = *ray * static_cast<double>(d);
            if (view.correction && region_contains(view.correction->region, s)) s = view.correction->apply(s);
            const double e = s.norm() - range_mm;
            if (std::abs(e) <= 15.0) near[count++] = e;
            if (std::isnan(nearest) || std::abs(e) < std::abs(nearest)) nearest = e;
        }
    if (count < 5) return std::abs(nearest);
    std::nth_element(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(count / 2),
                     near.begin() + static_cast<std::ptrdiff_t>(count));
    const auto ray = view.camera->ray(u, v);
    if (!n || !ray) return std::abs(near[count / 2]);
    return std::abs(n->dot(*ray * (range_mm + near[count / 2]) - q));
}

Rgb point_colour(const OverlayPoint& p, const OverlayStyle& style) {
    return style.refused ? kBad : residual_colour(p.residual_mm, style.colours);
}

}  // namespace

std::optional<double> median_valid_range(const Frame& f, int u, int v) {
    std::array<std::uint16_t, 25> d{};
    std::size_t n = 0;
    for (int y = std::max(0, v - 2); y <= std::min(f.height - 1, v + 2); ++y)
        for (int x = std::max(0, u - 2); x <= std::min(f.width - 1, u + 2); ++x)
            if (is_valid_depth(f.depth_at(x, y))) d[n++] = f.depth_at(x, y);
    if (n < 5) return std::nullopt;
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n / 2), d.begin() + static_cast<std::ptrdiff_t>(n));
    return static_cast<double>(d[n / 2]);
}

Rgb residual_colour(double residual_mm, const ResidualColours& c) {
    if (std::isnan(residual_mm)) return kNoDepth;
    if (residual_mm <= c.good_mm) return kGood;
    if (residual_mm <= c.bad_mm) return kFair;
    return kBad;
}

std::optional<Pixel> project_model_point(const CameraModel& camera, const Pose& T_camera_model, const Vec3& p_model) {
    const Vec3 q = T_camera_model * p_model;
    if (q.z() <= 0) return std::nullopt;
    const auto px = camera.project(q);
    if (!px || px->x() < -0.5 || px->y() < -0.5 || px->x() > camera.width() - 0.5 || px->y() > camera.height() - 0.5)
        return std::nullopt;
    return px;
}

std::vector<OverlayPoint> visible_model_points(const SceneView& view, const PointCloud& model, const Pose& T_camera_model) {
    const Frame& f = *view.frame;
    const CameraModel& cam = *view.camera;
    const int W = f.width, H = f.height;
    std::vector<OverlayPoint> facing;
    for (std::size_t i = 0; i < model.size(); ++i) {
        const Vec3 q = T_camera_model * model.points[i];
        std::optional<Vec3> n;
        if (model.has_normals()) n = T_camera_model.linear() * model.normals[i];
        // Grazing points sit on the silhouette, where a pixel sees the background as often as
        // the surface: their residual would say nothing about the pose.
        if (n && n->dot(-q.normalized()) < 0.3) continue;
        const auto px = project_model_point(cam, T_camera_model, model.points[i]);
        if (px) facing.push_back({*px, q, n, kNaN});
    }
    // The model's own nearer surface hides what is behind it: a small z-buffer of ranges.
    std::vector<float> nearest(static_cast<std::size_t>(W) * H, std::numeric_limits<float>::infinity());
    auto cell = [&](int u, int v) -> float& { return nearest[static_cast<std::size_t>(v) * W + u]; };
    for (const auto& p : facing) {
        const int u0 = static_cast<int>(std::lround(p.pixel.x())), v0 = static_cast<int>(std::lround(p.pixel.y()));
        for (int v = std::max(0, v0 - 2); v <= std::min(H - 1, v0 + 2); ++v)
            for (int u = std::max(0, u0 - 2); u <= std::min(W - 1, u0 + 2); ++u)
                cell(u, v) = std::min(cell(u, v), static_cast<float>(p.p_camera_mm.norm()));
    }
    std::vector<OverlayPoint> out;
    for (auto p : facing) {
        const int u = std::clamp(static_cast<int>(std::lround(p.pixel.x())), 0, W - 1);
        const int v = std::clamp(static_cast<int>(std::lround(p.pixel.y())), 0, H - 1);
        if (p.p_camera_mm.norm() > cell(u, v) + 4.0) continue;
        p.residual_mm = residual_near(view, u, v, p.p_camera_mm, p.normal_camera);
        out.push_back(p);
    }
    return out;
}

RgbImage render_overlay(const SceneView& view, const std::vector<OverlayPoint>& points, const OverlayStyle& style) {
    cv::Mat image = stretched_brightness(*view.frame);
    outline_region(image, view);
    for (const auto& p : points) cv::circle(image, to_cv(p.pixel), 2, scalar(point_colour(p, style)), cv::FILLED, cv::LINE_AA);
    return from_mat(image);
}

RgbImage render_orthographic_views(const SceneView& view, const std::vector<OverlayPoint>& points, const OverlayStyle& style,
                                   int side) {
    cv::Mat out(2 * side, side, CV_8UC3, cv::Scalar(18, 20, 24));
    FrameCloudParams fp;
    fp.pixel_stride = 3;
    PointCloud scene = frame_to_cloud(*view.frame, *view.camera, fp).cloud;
    if (view.correction) scene = apply_depth_correction(*view.correction, scene);
    // Centre and scale on the placed model; without one, on the scene's median point.
    Vec3 centre = Vec3::Zero();
    double radius = 150.0;
    if (!points.empty()) {
        Eigen::AlignedBox3d box;
        for (const auto& p : points) box.extend(p.p_camera_mm);
        centre = box.center();
        radius = std::max(30.0, 0.5 * box.diagonal().norm());
    } else if (!scene.empty()) {
        std::vector<double> z;
        for (const auto& p : scene.points) z.push_back(p.z());
        std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
        centre = Vec3(0, 0, z[z.size() / 2]);
        radius = 0.5 * centre.z();
    }
    const double scale = 0.5 * side / (1.5 * radius);  // pixels per mm
    auto draw = [&](int panel, int axis_right, const std::vector<Vec3>& pts, const std::vector<Rgb>& colours, int dot) {
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const Vec3 d = pts[i] - centre;
            const int x = static_cast<int>(std::lround(0.5 * side + scale * d[axis_right]));
            const int y = static_cast<int>(std::lround(0.5 * side + scale * d.y()));
            if (x < 0 || y < 0 || x >= side || y >= side) continue;
            const cv::Point c(x, y + panel * side);
            if (dot <= 1) out.at<cv::Vec3b>(c) = cv::Vec3b(colours[i].r, colours[i].g, colours[i].b);
            else cv::circle(out, c, dot, scalar(colours[i]), cv::FILLED);
        }
    };
    std::vector<Vec3> near;
    for (const auto& p : scene.points)
        if ((p - centre).norm() < 1.6 * radius) near.push_back(p);
    const std::vector<Rgb> grey(near.size(), Rgb{120, 125, 135});
    std::vector<Vec3> placed;
    std::vector<Rgb> colours;
    for (const auto& p : points) {
        placed.push_back(p.p_camera_mm);
        colours.push_back(point_colour(p, style));
    }
    for (int panel = 0; panel < 2; ++panel) {
        const int axis = panel == 0 ? 0 : 2;
        draw(panel, axis, near, grey, 1);
        draw(panel, axis, placed, colours, 1);
        cv::putText(out, panel == 0 ? "front (x, y)" : "side (z, y)", cv::Point(6, panel * side + 16), cv::FONT_HERSHEY_SIMPLEX,
                    0.45, cv::Scalar(200, 200, 210), 1, cv::LINE_AA);
        cv::line(out, cv::Point(0, panel * side), cv::Point(side - 1, panel * side), cv::Scalar(60, 64, 72));
    }
    // A 50 mm scale bar, so a residual can be judged against the anatomy's size.
    const int bar = static_cast<int>(std::lround(50.0 * scale));
    cv::line(out, cv::Point(8, 2 * side - 10), cv::Point(8 + bar, 2 * side - 10), cv::Scalar(200, 200, 210), 2);
    cv::putText(out, "50 mm", cv::Point(12 + bar, 2 * side - 6), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(200, 200, 210), 1,
                cv::LINE_AA);
    return from_mat(out);
}

RgbImage render_snapshot(const SceneView& view, const std::vector<OverlayPoint>& points, const OverlayStyle& style,
                         const std::vector<std::string>& caption) {
    const RgbImage overlay = render_overlay(view, points, style);
    const int side = overlay.height / 2;
    const RgbImage views = render_orthographic_views(view, points, style, side);
    const int caption_h = 8 + 20 * static_cast<int>(caption.size());
    cv::Mat out(overlay.height + caption_h, overlay.width + side, CV_8UC3, cv::Scalar(18, 20, 24));
    as_mat(overlay).copyTo(out(cv::Rect(0, 0, overlay.width, overlay.height)));
    as_mat(views).copyTo(out(cv::Rect(overlay.width, 0, side, 2 * side)));
    for (std::size_t i = 0; i < caption.size(); ++i)
        cv::putText(out, caption[i], cv::Point(8, overlay.height + 20 * static_cast<int>(i + 1)), cv::FONT_HERSHEY_SIMPLEX,
                    0.5, cv::Scalar(230, 230, 235), 1, cv::LINE_AA);
    return from_mat(out);
}

std::vector<std::uint8_t> encode_png(const RgbImage& image) {
    cv::Mat bgr;
    cv::cvtColor(as_mat(image), bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> out;
    cv::imencode(".png", bgr, out);
    return out;
}

std::vector<std::uint8_t> encode_jpeg(const RgbImage& image, int quality) {
    cv::Mat bgr;
    cv::cvtColor(as_mat(image), bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> out;
    cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, quality});
    return out;
}

}  // namespace easyreg::view
