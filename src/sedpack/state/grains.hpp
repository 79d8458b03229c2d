// Grain state, one array per property (structure of arrays). The engine's hot loops read
// position, orientation, velocities and write force and torque; shape, mass and the fixed flag
// are cold data written once at setup.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sedpack/geometry/ellipsoid.hpp"
#include "sedpack/geometry/spheroid.hpp"

namespace sedpack {

struct Grains {
  // --- hot: integrated every step ---
  std::vector<Vec3> x;  ///< centre [m]; x and y wrapped into the periodic box
  std::vector<Quat> q;  ///< orientation, unit quaternion body -> lab
  std::vector<Vec3> v;  ///< velocity [m/s]
  std::vector<Vec3> w;  ///< angular velocity, lab frame [rad/s] (derived from angmom)
  std::vector<Vec3>
      angmom;               ///< angular momentum in the body frame [kg m^2/s]: the integrated state
  std::vector<Vec3> force;  ///< net force of the current step [N]
  std::vector<Vec3> torque;  ///< net torque about the centre, lab frame [N m]
  // --- cold: set at setup ---
  /// Semi-axes a (body x) and b (body z) of every grain; a spheroid's symmetry axis is body z.
  std::vector<Spheroid> shape;
  /// Semi-axis along body y of every grain, or empty when every grain is a spheroid (c = a).
  /// Triaxial grains are stepped by the engine with EllipsoidShape (engine/shape_policy.hpp),
  /// archived in checkpoints, read and written by particles.csv and the LAMMPS data files,
  /// measured by the analysis and drawn by the VTK and XYZ writers and the renderer; the spheroid
  /// engine refuses a state that has them (require_spheroids).
  std::vector<double> c;
  std::vector<double> mass;         ///< [kg]
  std::vector<Vec3> inertia;        ///< body-frame principal moments [kg m^2]
  std::vector<std::uint8_t> fixed;  ///< 1 = held in place (base layer)
  std::vector<std::int64_t> id;     ///< stable identifier written to outputs

  [[nodiscard]] std::size_t size() const { return x.size(); }
  /// True when some grain is not a spheroid (its c differs from its a).
  [[nodiscard]] bool has_triaxial() const {
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (is_triaxial(k)) return true;
    }
    return false;
  }
  /// Grain k is triaxial: its c differs from its a.
  [[nodiscard]] bool is_triaxial(std::size_t k) const { return !c.empty() && c[k] != shape[k].a; }
  /// Grain k's semi-axis along body y (a for a spheroid).
  [[nodiscard]] double semi_axis_y(std::size_t k) const { return c.empty() ? shape[k].a : c[k]; }
  /// Grain k's semi-axes along body x, y, z.
  [[nodiscard]] Ellipsoid ellipsoid(std::size_t k) const {
    return {shape[k].a, c.empty() ? shape[k].a : c[k], shape[k].b};
  }

  /// Appends one grain at rest; mass and inertia from the shape and density.
  void add(std::int64_t gid, const Spheroid& s, double density, const Vec3& pos, const Quat& ori,
           bool is_fixed) {
    const double m = density * s.volume();
    id.push_back(gid);
    x.push_back(pos);
    q.push_back(ori.normalized());
    v.push_back(Vec3::Zero());
    w.push_back(Vec3::Zero());
    angmom.push_back(Vec3::Zero());
    force.push_back(Vec3::Zero());
    torque.push_back(Vec3::Zero());
    shape.push_back(s);
    mass.push_back(m);
    inertia.push_back(s.body_inertia(m));
    fixed.push_back(is_fixed ? 1 : 0);
    if (!c.empty()) c.push_back(s.a);
  }
  /// Appends one grain of semi-axes e (body x, y, z) at rest; mass and inertia from e and the
  /// density (for ay = ax those of the spheroid, the same bits as add(Spheroid)). The first such
  /// grain gives every grain before it its c = a.
  void add(std::int64_t gid, const Ellipsoid& e, double density, const Vec3& pos, const Quat& ori,
           bool is_fixed) {
    if (c.size() < size()) {
      c.resize(size());
      for (std::size_t k = 0; k < size(); ++k) c[k] = shape[k].a;
    }
    add(gid, Spheroid{e.ax, e.az}, density, pos, ori, is_fixed);  // pushes c = a unless c is empty
    if (c.size() < size()) {
      c.push_back(e.ay);
    } else {
      c.back() = e.ay;
    }
    if (e.ay != e.ax) {  // a spheroid keeps the spheroid's mass and inertia, bit for bit
      const double m = density * e.volume();
      mass.back() = m;
      inertia.back() = e.body_inertia(m);
    }
  }
  /// Sets the body-frame angular momentum from the lab angular velocity w (after w was set from a
  /// file, for example): L_body = I * (R^T w).
  void sync_angmom_from_w() {
    for (std::size_t k = 0; k < size(); ++k) {
      angmom[k] = inertia[k].cwiseProduct(q[k].conjugate() * w[k]);
    }
  }
  /// Reorders the grains: grain m of the result is grain order[m] of this (order is a
  /// permutation of 0 .. size() - 1); ids move with their grains.
  void permute(const std::vector<std::size_t>& order) {
    const auto apply = [&order](auto& a) {
      auto out = a;
      for (std::size_t m = 0; m < order.size(); ++m) out[m] = a[order[m]];
      a = std::move(out);
    };
    apply(x);
    apply(q);
    apply(v);
    apply(w);
    apply(angmom);
    apply(force);
    apply(torque);
    apply(shape);
    if (!c.empty()) apply(c);
    apply(mass);
    apply(inertia);
    apply(fixed);
    apply(id);
  }
  void reserve(std::size_t n) {
    x.reserve(n);
    q.reserve(n);
    v.reserve(n);
    w.reserve(n);
    angmom.reserve(n);
    force.reserve(n);
    torque.reserve(n);
    shape.reserve(n);
    mass.reserve(n);
    inertia.reserve(n);
    fixed.reserve(n);
    id.reserve(n);
  }
};

/// Throws std::invalid_argument naming `what` when g holds a triaxial grain: for code that takes
/// spheroids only (Grains::c; the spheroid engine).
inline void require_spheroids(const Grains& g, const char* what) {
  if (g.has_triaxial()) {
    throw std::invalid_argument(std::string(what) +
                                ": triaxial grains (a semi-axis c different from a) are not "
                                "supported here (docs/PHYSICS.md, \"Triaxial ellipsoids\")");
  }
}

}  // namespace sedpack
