#include "easyreg/calibration/intrinsics.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace easyreg {
namespace {

std::vector<cv::Point3f> board_points(const ChessboardSpec& b) {
    std::vector<cv::Point3f> pts;
    for (const Vec3& p : chessboard_points(b))
        pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    return pts;
}

double reprojection_rmse(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                         const cv::Mat& K, const cv::Mat& dist, const cv::Mat& rvec, const cv::Mat& tvec) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rvec, tvec, K, dist, proj);
    double ss = 0.0;
    for (std::size_t i = 0; i < img.size(); ++i) {
        const cv::Point2f d = proj[i] - img[i];
        ss += d.x * d.x + d.y * d.y;
    }
    return std::sqrt(ss / static_cast<double>(img.size()));
}

void mean_sd(const std::vector<double>& v, double& mean, double& sd) {
    mean = sd = 0.0;
    if (v.empty()) return;
    mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0.0;
    for (double x : v) ss += (x - mean) * (x - mean);
    sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
}

}  // namespace

std::optional<std::vector<Eigen::Vector2d>> detect_chessboard(const GrayImage& im, const ChessboardSpec& board) {
    if (im.width <= 0 || im.height <= 0 || im.pixels.size() != static_cast<std::size_t>(im.width) * im.height)
        return std::nullopt;
    const cv::Mat m(im.height, im.width, CV_8UC1, const_cast<std::uint8_t*>(im.pixels.data()));
    std::vector<cv::Point2f> c;
    if (!cv::findChessboardCorners(m, cv::Size(board.cols, board.rows), c,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return std::nullopt;
    // The refinement window must stay inside one square: a fixed 23-pixel window suits
    // photographs, but the AHAT camera sees a 30 mm square at 450 mm as about 12 pixels, and a
    // window reaching the next corners pulls every corner off by pixels.
    std::vector<double> spacing;
    for (int r = 0; r < board.rows; ++r)
        for (int k = 0; k < board.cols; ++k) {
            const auto& a = c[static_cast<std::size_t>(r * board.cols + k)];
            if (k + 1 < board.cols) {
                const auto& b = c[static_cast<std::size_t>(r * board.cols + k + 1)];
                spacing.push_back(std::hypot(a.x - b.x, a.y - b.y));
            }
            if (r + 1 < board.rows) {
                const auto& b = c[static_cast<std::size_t>((r + 1) * board.cols + k)];
                spacing.push_back(std::hypot(a.x - b.x, a.y - b.y));
            }
        }
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    const double median_spacing = spacing[spacing.size() / 2];
    // OpenCV's usual 11-pixel half-window where squares are large (photographs), else about
    // half a square.
    const int half = median_spacing >= 26.0 ? 11 : std::clamp(static_cast<int>(median_spacing / 2) - 1, 2, 11);
    cv::cornerSubPix(m, c, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    std::vector<Eigen::Vector2d> out;
    for (const auto& q : c) out.emplace_back(q.x, q.y);
    return out;
}

std::vector<Vec3> chessboard_points(const ChessboardSpec& b) {
    std::vector<Vec3> pts;
    for (int r = 0; r < b.rows; ++r)
        for (int c = 0; c < b.cols; ++c) pts.emplace_back(c * b.square_mm, r * b.square_mm, 0.0);
    return pts;
}


IntrinsicsResult calibrate_intrinsics(const std::vector<GrayImage>& images, const ChessboardSpec& board,
                                      const IntrinsicsParams& p, const std::function<void(int, int)>& progress) {
    if (board.cols < 2 || board.rows < 2 || !(board.square_mm > 0))
        throw std::invalid_argument("board: need at least 2x2 inner corners and a positive square size");
    if (!(p.eval_fraction >= 0.0 && p.eval_fraction < 1.0)) throw std::invalid_argument("eval fraction must be in [0, 1)");
    IntrinsicsResult res;
    const std::vector<cv::Point3f> obj = board_points(board);
    std::vector<std::vector<cv::Point2f>> corners(images.size());
    // The calibration's image size: the most common one (a stray first image must not make
    // every good one "the wrong size").
    std::map<std::pair<int, int>, int> sizes;
    for (const auto& im : images) ++sizes[{im.width, im.height}];
    cv::Size size;
    int most = 0;
    for (const auto& [wh, n] : sizes)
        if (n > most) most = n, size = cv::Size(wh.first, wh.second);
    for (std::size_t i = 0; i < images.size(); ++i) {
        const GrayImage& im = images[i];
        ImageCalibration ic;
        ic.name = im.name;
        if (cv::Size(im.width, im.height) != size) {
            ic.rejected_reason = "size " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                                 " differs from the other images' " + std::to_string(size.width) + "x" +
                                 std::to_string(size.height);
        } else {
            if (auto c = detect_chessboard(im, board)) {
                ic.found = true;
                ic.corners = *c;
                for (const auto& q : *c) corners[i].emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
            } else {
                ic.rejected_reason = "the " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                                     " board was not found";
            }
        }
        res.images.push_back(std::move(ic));
        if (progress) progress(static_cast<int>(i + 1), static_cast<int>(images.size()));
    }
    // Held-out split among the images with a board, reproducible for a seed.
    std::vector<std::size_t> found;
    for (std::size_t i = 0; i < images.size(); ++i)
        if (res.images[i].found) found.push_back(i);
    std::vector<std::size_t> order = found;
    std::mt19937_64 rng(p.seed);
    std::shuffle(order.begin(), order.end(), rng);
    const auto n_eval = static_cast<std::size_t>(std::floor(p.eval_fraction * static_cast<double>(order.size())));
    for (std::size_t k = 0; k < n_eval; ++k) res.images[order[k]].held_out = true;
    std::vector<std::vector<cv::Point3f>> obj_cal;
    std::vector<std::vector<cv::Point2f>> img_cal;
    std::vector<std::size_t> cal_idx;
    for (std::size_t i : found)
        if (!res.images[i].held_out) obj_cal.push_back(obj), img_cal.push_back(corners[i]), cal_idx.push_back(i);
    if (static_cast<int>(img_cal.size()) < p.min_calibration_images)
        throw std::invalid_argument("the board was found in " + std::to_string(found.size()) + " of " +
                                    std::to_string(images.size()) + " images, " + std::to_string(img_cal.size()) +
                                    " for calibration; need at least " + std::to_string(p.min_calibration_images));
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const int flags = p.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
    res.opencv_rms_px = cv::calibrateCamera(obj_cal, img_cal, size, K, dist, rvecs, tvecs, flags);
    std::vector<double> cal_err, eval_err;
    for (std::size_t k = 0; k < cal_idx.size(); ++k) {
        auto& ic = res.images[cal_idx[k]];
        ic.rmse_px = reprojection_rmse(obj, corners[cal_idx[k]], K, dist, rvecs[k], tvecs[k]);
        cal_err.push_back(ic.rmse_px);
    }
    for (std::size_t i : found) {
        auto& ic = res.images[i];
        if (!ic.held_out) continue;
        // Held out: the board's pose from these intrinsics, then the error of its corners.
        cv::Mat rvec, tvec;
        if (!cv::solvePnP(obj, corners[i], K, dist, rvec, tvec)) {
            ic.rejected_reason = "held out, but its board pose could not be solved";
            continue;
        }
        ic.rmse_px = reprojection_rmse(obj, corners[i], K, dist, rvec, tvec);
        eval_err.push_back(ic.rmse_px);
    }
    mean_sd(cal_err, res.calibration_mean_px, res.calibration_sd_px);
    mean_sd(eval_err, res.evaluation_mean_px, res.evaluation_sd_px);
    res.calibration_images = static_cast<int>(cal_err.size());
    res.evaluation_images = static_cast<int>(eval_err.size());
    PinholeIntrinsics& c = res.camera;
    c.width = size.width;
    c.height = size.height;
    c.fx = K.at<double>(0, 0), c.fy = K.at<double>(1, 1), c.cx = K.at<double>(0, 2), c.cy = K.at<double>(1, 2);
    for (int k = 0; k < 5 && k < static_cast<int>(dist.total()); ++k) c.distortion[k] = dist.at<double>(k);
    return res;
}

}  // namespace easyreg
