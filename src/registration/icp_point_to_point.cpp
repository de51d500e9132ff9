#include "easyreg/core/rigid_fit.hpp"
#include "icp_core.hpp"

namespace easyreg::detail {

Pose point_to_point_step(const std::vector<IcpPair>& pairs, const std::vector<double>& w) {
    // Closed form for fixed pairs and weights.
    std::vector<Vec3> from(pairs.size()), to(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        from[k] = pairs[k].src;
        to[k] = pairs[k].q;
    }
    return rigid_fit(from, to, w);
}

}  // namespace easyreg::detail
