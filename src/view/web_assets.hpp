#pragma once
// The web view's page (web/index.html, app.js, style.css), embedded at build time.
#include <string>
#include <vector>

namespace easyreg::view::detail {

struct WebAsset {
    std::string path;
    std::string content;
    std::string mime;
};

[[nodiscard]] const std::vector<WebAsset>& web_assets();

}  // namespace easyreg::view::detail
