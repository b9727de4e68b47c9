#pragma once
// The model that predicts a deployment, as the prediction reads it (where it came from is
// resolved in workflow/).
#include <string>

#include "pneuforce/plant/params.hpp"

namespace pneuforce::rig::detail {

struct PlantSource {
  plant::Params params;
  std::string source;
};

}  // namespace pneuforce::rig::detail
