#include "registration/cad_model.hpp"

namespace sram {

// Placeholder index: exact brute force until the kd-tree lands.
struct CadModel::Index {};

CadModel::CadModel(Loop contour, double /*spacing_mm*/) : contour_(std::move(contour)) {}
CadModel::~CadModel() = default;
CadModel::CadModel(CadModel&&) noexcept = default;
CadModel& CadModel::operator=(CadModel&&) noexcept = default;

ClosestPoint CadModel::closest_point(const Vec2& q) const { return sram::closest_point(contour_, q); }

}  // namespace sram
