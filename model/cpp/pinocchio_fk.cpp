// pinocchio_fk: writes a CasADi Function of one frame's forward kinematics, derived by Pinocchio.
//
// Usage: pinocchio_fk MODEL FRAME_ID NAME OUTPUT
//
// Loads MODEL, a Pinocchio model in its binary serialization: the arm's chain exactly as
// pcvcc/model/urdf.py built it from the URDF (joints off the chain locked, continuous joints
// made revolute, placements relative to the base link and snapped), so that this route and the
// Python ones share one model. Casts it to casadi::SX, runs the kinematics on a symbolic
// configuration and saves the SX Function
//   NAME(theta[nq]) -> (p[3], R[3x3], J[3 x nq])
// (frame FRAME_ID's origin and rotation in the base frame, and the origin's Jacobian
// dp/dtheta from Pinocchio's geometric frame Jacobian) with casadi::Function::save to OUTPUT.
// It exists because the pip wheels of Pinocchio lack the Python module pinocchio.casadi but ship
// the C++ headers of the same interface; pcvcc/model/cpp_helper.py compiles and runs it.
//
// Exit status: 0 on success, 2 on bad arguments or an unusable model, 1 on any other error.

#include <exception>
#include <iostream>
#include <string>

#include <casadi/casadi.hpp>

#include "pinocchio/autodiff/casadi.hpp"

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/model.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/serialization.hpp"

namespace
{
  using ModelSX = pinocchio::ModelTpl<casadi::SX>;
  using DataSX = pinocchio::DataTpl<casadi::SX>;
  using VectorSX = Eigen::Matrix<casadi::SX, Eigen::Dynamic, 1>;

  int fail(int status, const std::string & message)
  {
    std::cerr << "pinocchio_fk: " << message << std::endl;
    return status;
  }
} // namespace

int main(int argc, char ** argv)
{
  if (argc != 5)
    return fail(2, "usage: pinocchio_fk MODEL FRAME_ID NAME OUTPUT");
  const std::string model_path = argv[1], frame_arg = argv[2], name = argv[3], output = argv[4];

  try
  {
    pinocchio::Model model;
    model.loadFromBinary(model_path);

    // The Python side builds and checks the model; these checks only keep a direct caller from
    // getting a silently wrong Function (e.g. a continuous joint would need (cos, sin) per angle).
    std::size_t used = 0;
    const unsigned long frame_id = std::stoul(frame_arg, &used);
    if (used != frame_arg.size() || frame_id >= model.frames.size())
      return fail(2, "frame index '" + frame_arg + "' is not a frame of " + model_path);
    if (model.nq != model.nv)
      return fail(2, "the model has joints whose configuration is not one angle (nq != nv)");

    const ModelSX model_sx = model.cast<casadi::SX>();
    DataSX data_sx(model_sx);

    // One SX symbol per joint so that the saved Function's input is a plain dense nq x 1 vector.
    const casadi::SX theta = casadi::SX::sym("theta", model.nq);
    VectorSX q(model.nq);
    for (Eigen::Index i = 0; i < model.nq; ++i)
      q[i] = theta(static_cast<casadi_int>(i));

    // computeJointJacobians runs the forward kinematics too: one pass gives placements and axes
    pinocchio::computeJointJacobians(model_sx, data_sx, q);
    pinocchio::updateFramePlacements(model_sx, data_sx);

    const auto & placement = data_sx.oMf[frame_id];
    Eigen::Matrix<casadi::SX, 6, Eigen::Dynamic> J6(6, model.nv);
    J6.setZero();
    pinocchio::getFrameJacobian(model_sx, data_sx, frame_id, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    casadi::SX p = casadi::SX::zeros(3, 1);
    casadi::SX R = casadi::SX::zeros(3, 3);
    casadi::SX J = casadi::SX::zeros(3, model.nv);
    for (int r = 0; r < 3; ++r)
    {
      p(r) = placement.translation()[r];
      for (int c = 0; c < 3; ++c)
        R(r, c) = placement.rotation()(r, c);
      for (Eigen::Index c = 0; c < model.nv; ++c)
        J(r, static_cast<casadi_int>(c)) = J6(r, c);
    }

    casadi::Function f(name, {theta}, {p, R, J}, {"theta"}, {"p", "R", "J"});
    f.save(output);
  }
  catch (const std::exception & e)
  {
    return fail(1, e.what());
  }
  return 0;
}
