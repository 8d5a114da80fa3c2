// bench_kinematics: the kinematics half of the pipeline a C++ user would build instead of
// pcvcc's step: Pinocchio's numeric forward kinematics and frame Jacobian of both arms, per
// state (the QP half, daqp on Eq. 12, is counted by pcvcc bench from daqp's own C).
//
// Usage: bench_kinematics MODEL_LEFT FRAME_ID_LEFT MODEL_RIGHT FRAME_ID_RIGHT STATES CALLS
//
// MODEL_*: each arm's chain model in Pinocchio's binary serialization, the same one pcvcc's step
// is built from (pcvcc.model.urdf.ArmModel.binary(): joints off the chain locked, placements
// snapped), so both sides compute the same arm; FRAME_ID_*: the end-effector frame's index.
// STATES: raw little-endian doubles, per state the left arm's joint angles then the right's.
// Every call of pcvcc_bench_kinematics (the function callgrind counts) computes, for both arms,
// computeFrameJacobian (forward kinematics and the 6 x m Jacobian, LOCAL_WORLD_ALIGNED) and the
// frame's position: what Eq. 12's K and r need from the arms. Prints a checksum of the results.
// Exit status: 0, 2 on bad arguments or an unusable model.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/serialization.hpp"

namespace
{
  struct Arm
  {
    pinocchio::Model model;
    pinocchio::Data data;
    pinocchio::FrameIndex frame;
    pinocchio::Data::Matrix6x J;
  };

  Arm load(const std::string & model, const std::string & frame)
  {
    Arm arm;
    arm.model.loadFromBinary(model);
    arm.data = pinocchio::Data(arm.model);
    arm.frame = static_cast<pinocchio::FrameIndex>(std::stoul(frame));
    if (arm.frame >= arm.model.frames.size())
      throw std::invalid_argument("frame index " + frame + " is not a frame of " + model);
    arm.J = pinocchio::Data::Matrix6x::Zero(6, arm.model.nv);
    return arm;
  }
}

extern "C" __attribute__((noinline)) double pcvcc_bench_kinematics(void * left, void * right, const double * q);

// Both arms' hand position and 6 x m Jacobian at joint angles q (left then right); returns a
// sum of them so that nothing is optimised away.
extern "C" __attribute__((noinline)) double pcvcc_bench_kinematics(void * left, void * right, const double * q)
{
  double sum = 0.0;
  Arm * arms[2] = {static_cast<Arm *>(left), static_cast<Arm *>(right)};
  int offset = 0;
  for (Arm * arm : arms)
  {
    Eigen::Map<const Eigen::VectorXd> qa(q + offset, arm->model.nq);
    pinocchio::computeFrameJacobian(arm->model, arm->data, qa, arm->frame, pinocchio::LOCAL_WORLD_ALIGNED, arm->J);
    sum += arm->data.oMf[arm->frame].translation().sum() + arm->J.sum();
    offset += arm->model.nq;
  }
  return sum;
}

int main(int argc, char ** argv)
{
  if (argc != 7)
  {
    std::cerr << "usage: bench_kinematics MODEL_LEFT FRAME_ID_LEFT MODEL_RIGHT FRAME_ID_RIGHT STATES CALLS\n";
    return 2;
  }
  Arm left, right;
  try
  {
    left = load(argv[1], argv[2]);
    right = load(argv[3], argv[4]);
  }
  catch (const std::exception & e)
  {
    std::cerr << "bench_kinematics: " << e.what() << "\n";
    return 2;
  }
  const std::size_t width = static_cast<std::size_t>(left.model.nq + right.model.nq);
  std::vector<double> states;
  {
    std::ifstream f(argv[5], std::ios::binary | std::ios::ate);
    std::streamsize bytes = f.tellg();
    f.seekg(0);
    states.resize(static_cast<std::size_t>(bytes) / sizeof(double));
    f.read(reinterpret_cast<char *>(states.data()), bytes);
  }
  const std::size_t n = states.size() / width;
  const long calls = std::stol(argv[6]);
  if (n == 0 || calls < 1)
  {
    std::cerr << "bench_kinematics: no states\n";
    return 2;
  }
  double check = 0.0;
  for (long k = 0; k < calls; ++k)
    check += pcvcc_bench_kinematics(&left, &right, states.data() + (static_cast<std::size_t>(k) % n) * width);
  std::printf("{\"calls\": %ld, \"states\": %zu, \"checksum\": %.17g}\n", calls, n, check);
  return 0;
}
