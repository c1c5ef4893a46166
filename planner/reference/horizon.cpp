#include "planner/reference/horizon.hpp"

namespace planner::reference {

template ReferenceStatus sampleHorizon<config::horizon::kKnots + 1>(
    const Path&, const ForceProfile&, double, double, ConfigReferenceHorizon&) noexcept;

}  // namespace planner::reference
