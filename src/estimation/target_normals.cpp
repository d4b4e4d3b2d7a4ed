#include "estimation/target_normals.h"

#include <stdexcept>
#include <string>

namespace fpps {
namespace {

// Unit normals at the finite points from one per given point (w = 0 where none).
Normals finiteNormals(const std::vector<Eigen::Vector3f>& given, const FiniteCloud& target) {
  if (given.size() != target.given().size())
    throw std::invalid_argument("fpps: " + std::to_string(given.size()) + " normals for a target of " +
                                std::to_string(target.given().size()) + " points");
  Normals out;
  out.nxyz.assign(4 * target.finite().size(), 0.0f);
  for (std::size_t i = 0; i < target.finite().size(); ++i) {
    const Eigen::Vector3f n = given[target.givenIndex(i)];
    if (!n.allFinite() || n.squaredNorm() < 1e-12f) continue;
    const Eigen::Vector3f u = n.normalized();
    for (int a = 0; a < 3; ++a) out.nxyz[4 * i + std::size_t(a)] = u(a);
    out.nxyz[4 * i + 3] = 1.0f;
    ++out.valid;
  }
  return out;
}

}  // namespace

void TargetNormals::setGiven(std::vector<Eigen::Vector3f> normals) {
  given_ = std::move(normals);
  dirty_ = true;
}

void TargetNormals::prepare(const FiniteCloud& target, const NormalOptions& options, TargetModel& model) {
  if (field_) spare_ = std::move(field_);
  cloud_ = &target.finite();
  options_ = options;
  normals_ = Normals();
  if (!given_.empty()) normals_ = finiteNormals(given_, target);
  // A backend that fuses the cost takes these, or estimates its own; else
  // the host's come on demand (radius or k nearest alike).
  model.normals = whole() ? &normals_ : nullptr;
  model.normal_options = options;
  dirty_ = false;
}

void TargetNormals::startField(const TargetModel& model) {
  const bool own = model.grid && gridServesNormals(*model.grid, *cloud_, options_);
  const std::shared_ptr<const TargetGrid>& grid = own ? model.grid : model.other_grid;  // (the field checks it)
  if (!spare_) {
    field_ = std::make_unique<NormalField>(*cloud_, options_, grid);
    return;
  }
  spare_->reset(*cloud_, options_, grid);
  field_ = std::move(spare_);
}

const float* TargetNormals::at(const Correspondences& matches, const TargetModel& model) {
  if (!field_ && !whole()) startField(model);  // the backend declined the pass: the host adapter sums
  if (!field_) return normals_.nxyz.data();
  requireAt(*field_, matches);
  return field_->normal(0);
}

void requireAt(NormalField& field, const Correspondences& matches) {
  std::vector<std::uint32_t> targets;
  targets.reserve(matches.size());
  for (const Correspondence& c : matches) targets.push_back(c.target_index);
  field.require(targets);
}

const Normals& TargetNormals::known(Backend& backend) {
  if (field_) return field_->normals();
  if (!whole()) normals_ = backend.targetNormals();
  return normals_;
}

}  // namespace fpps
