#include "easyreg/io/image_io.hpp"

#include <array>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/file_util.hpp"

namespace easyreg {

GrayImage read_gray_image(const std::filesystem::path& path) {
    // Gray, keeping 16 bits when the file has them (AHAT reflectivity exported as PNG).
    const cv::Mat m = cv::imread(path.string(), cv::IMREAD_ANYDEPTH);
    if (m.empty()) throw InputError(path.string() + ": not a readable image");
    if (m.depth() == CV_16U) {
        std::vector<std::uint16_t> ab(m.begin<std::uint16_t>(), m.end<std::uint16_t>());
        return normalise_active_brightness(ab, m.cols, m.rows, path.filename().string());
    }
    cv::Mat g8;
    m.convertTo(g8, CV_8U);
    GrayImage g{path.filename().string(), g8.cols, g8.rows, {}};
    g.pixels.assign(g8.datastart, g8.dataend);
    return g;
}

void save_corner_coverage_png(const std::filesystem::path& path, int width, int height,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners) {
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(30, 30, 30));
    for (std::size_t k = 0; k < corners.size(); ++k) {
        cv::Mat hue(1, 1, CV_8UC3, cv::Scalar(static_cast<int>(k * 37 % 180), 200, 255));
        cv::cvtColor(hue, hue, cv::COLOR_HSV2BGR);
        const cv::Vec3b c = hue.at<cv::Vec3b>(0, 0);
        for (const auto& p : corners[k])
            cv::circle(img, cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))), 3,
                       cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
    }
    cv::rectangle(img, cv::Point(0, 0), cv::Point(width - 1, height - 1), cv::Scalar(200, 200, 200));
    std::vector<uchar> png;
    if (!cv::imencode(".png", img, png)) throw OutputError(path.string() + ": PNG encoding failed");
    write_file_atomically(path, [&](std::ostream& os) { os.write(reinterpret_cast<const char*>(png.data()), png.size()); });
}

namespace {

template <typename Lens, std::size_t N>
void write_camera_yaml(const std::filesystem::path& path, const char* model, const Lens& c,
                       const std::array<double, N>& coefficients,
                       const std::vector<std::pair<std::string, double>>& extras) {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs << "image_width" << c.width << "image_height" << c.height << "camera_model" << model;
    const cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    cv::Mat d(static_cast<int>(N), 1, CV_64F);
    for (std::size_t k = 0; k < N; ++k) d.at<double>(static_cast<int>(k)) = coefficients[k];
    fs << "camera_matrix" << K << "distortion_coefficients" << d;
    for (const auto& [k, v] : extras) fs << k << v;
    const std::string text = fs.releaseAndGetString();
    write_file_atomically(path, [&](std::ostream& os) { os << text; });
}

/// A matrix node, read only once the shape it claims is one it holds: OpenCV sizes the
/// allocation from rows x cols before it reads the data (a fuzzed `rows` asked for 48 GB).
cv::Mat read_matrix(const cv::FileNode& node, const std::filesystem::path& path, const char* key) {
    cv::Mat m;
    if (node.empty() || node.isNone()) return m;
    if (node.isMap()) {
        constexpr int kMaxSide = 16;  // a camera matrix or a distortion vector
        const int rows = static_cast<int>(node["rows"]), cols = static_cast<int>(node["cols"]);
        const cv::FileNode data = node["data"];
        const std::size_t held = data.isSeq() ? data.size() : 0;
        if (rows <= 0 || cols <= 0 || rows > kMaxSide || cols > kMaxSide ||
            held != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
            throw InputError(path.string() + ": " + key + " claims " + std::to_string(rows) + " x " +
                             std::to_string(cols) + " and holds " + std::to_string(held) + " values");
    }
    node >> m;
    return m;
}

}  // namespace

void save_camera_yaml(const std::filesystem::path& path, const PinholeIntrinsics& c,
                      const std::vector<std::pair<std::string, double>>& extras) {
    write_camera_yaml(path, "pinhole", c, c.distortion, extras);
}

PinholeIntrinsics read_camera_yaml(const std::filesystem::path& path) {
    cv::FileStorage fs;
    try {
        if (!fs.open(path.string(), cv::FileStorage::READ)) throw InputError(path.string() + ": cannot open camera YAML");
    } catch (const cv::Exception& e) {
        throw InputError(path.string() + ": not OpenCV YAML (" + e.msg + ")");
    }
    PinholeIntrinsics c;
    try {
        cv::Mat K, d;
        std::string model;
        K = read_matrix(fs["camera_matrix"], path, "camera_matrix");
        d = read_matrix(fs["distortion_coefficients"], path, "distortion_coefficients");
        fs["image_width"] >> c.width;
        fs["image_height"] >> c.height;
        fs["camera_model"] >> model;
        if (!model.empty() && model != "pinhole")
            throw InputError(path.string() + ": camera_model '" + model + "' is not a pinhole model");
        if (K.rows != 3 || K.cols != 3 || c.width <= 0 || c.height <= 0)
            throw InputError(path.string() + ": needs image_width, image_height and a 3x3 camera_matrix");
        if (!d.empty() && d.total() != 4 && d.total() != 5)
            throw InputError(path.string() + ": " + std::to_string(d.total()) +
                             " distortion coefficients; the pinhole model takes k1 k2 p1 p2 [k3]");
        K.convertTo(K, CV_64F);
        c.fx = K.at<double>(0, 0), c.fy = K.at<double>(1, 1), c.cx = K.at<double>(0, 2), c.cy = K.at<double>(1, 2);
        if (!(c.fx > 0 && c.fy > 0)) throw InputError(path.string() + ": focal lengths must be positive");
        if (!d.empty()) {
            d.convertTo(d, CV_64F);
            for (int k = 0; k < static_cast<int>(d.total()); ++k) c.distortion[k] = d.at<double>(k);
        }
    } catch (const cv::Exception& e) {
        throw InputError(path.string() + ": malformed camera YAML (" + e.msg + ")");
    }
    return c;
}

void save_camera_yaml(const std::filesystem::path& path, const FisheyeIntrinsics& c,
                      const std::vector<std::pair<std::string, double>>& extras) {
    write_camera_yaml(path, "fisheye", c, c.k, extras);
}

std::unique_ptr<CameraModel> read_camera_model_yaml(const std::filesystem::path& path) {
    std::string model;
    try {
        cv::FileStorage fs;
        if (!fs.open(path.string(), cv::FileStorage::READ)) throw InputError(path.string() + ": cannot open camera YAML");
        fs["camera_model"] >> model;
        if (model != "fisheye") return std::make_unique<PinholeCamera>(read_camera_yaml(path));
        cv::Mat K, d;
        FisheyeIntrinsics c;
        K = read_matrix(fs["camera_matrix"], path, "camera_matrix");
        d = read_matrix(fs["distortion_coefficients"], path, "distortion_coefficients");
        fs["image_width"] >> c.width;
        fs["image_height"] >> c.height;
        if (K.rows != 3 || K.cols != 3 || c.width <= 0 || c.height <= 0)
            throw InputError(path.string() + ": needs image_width, image_height and a 3x3 camera_matrix");
        if (d.total() != 4)
            throw InputError(path.string() + ": " + std::to_string(d.total()) +
                             " distortion coefficients; the fisheye model takes k1 k2 k3 k4");
        K.convertTo(K, CV_64F);
        d.convertTo(d, CV_64F);
        c.fx = K.at<double>(0, 0), c.fy = K.at<double>(1, 1), c.cx = K.at<double>(0, 2), c.cy = K.at<double>(1, 2);
        if (!(c.fx > 0 && c.fy > 0)) throw InputError(path.string() + ": focal lengths must be positive");
        for (int k = 0; k < 4; ++k) c.k[k] = d.at<double>(k);
        return std::make_unique<FisheyeCamera>(c);
    } catch (const cv::Exception& e) {
        throw InputError(path.string() + ": not OpenCV camera YAML (" + e.msg + ")");
    }
}

}  // namespace easyreg
