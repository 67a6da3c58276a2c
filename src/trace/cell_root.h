/// \file cell_root.h
/// \brief The exact intersection of a ray with the trilinear field inside
/// one cell: the field along the ray is a cubic in t; its first root is
/// found after splitting [0, T] at the cubic's extrema, so that two
/// crossings inside one cell are never merged.
#pragma once

namespace isc {

/// Corner values c[i + 2j + 4k] of the cell, the ray's local coordinates
/// u0 (in [0,1]^3, at t = 0) and direction du; the segment is t in [0, T].
/// A point is inside the solid where field >= iso. Returns true and the
/// first t whose state differs from `inside` (the ray's state where it
/// started), if any: where the field only touches the isovalue (a double
/// root, a plateau at it) nothing is crossed.
bool cellFirstRoot(const double c[8], double iso, const double u0[3],
                   const double du[3], double T, bool inside,
                   double& t) noexcept;

/// The same with `inside` taken at t = 0 of this cell.
bool cellFirstRoot(const double c[8], double iso, const double u0[3],
                   const double du[3], double T, double& t) noexcept;

/// The cubic's coefficients: field(t) = k[3] t^3 + k[2] t^2 + k[1] t + k[0].
void cellCubic(const double c[8], const double u0[3], const double du[3],
               double k[4]) noexcept;

}  // namespace isc
