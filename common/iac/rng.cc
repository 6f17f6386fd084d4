#include "common/iac/rng.h"

#include <sstream>
#include <stdexcept>

namespace iac {

std::string Rng::Save() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

void Rng::Restore(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 e;
  in >> e;
  if (in.fail()) throw std::invalid_argument("generator state is not a saved mt19937_64 state");
  engine_ = e;
}

}  // namespace iac
