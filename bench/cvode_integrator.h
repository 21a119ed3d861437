// SUNDIALS CVODE (BDF, dense direct linear solver, difference-quotient
// Jacobian) behind the Advance() interface of the project's integrators, so
// that RunClosedLoop drives it with the same right-hand side
// (ClosedLoop<double>::Derivative), the same breakpoints and the same modes.
// CVODE is re-initialised at every breakpoint (CVodeReInit) and stopped at the
// next one (CVodeSetStopTime). Benchmark-only: the library does not use it.
#pragma once

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Dense>

#include "scaratune/simulation/integrator.h"

namespace scaratune::bench {

class CvodeIntegrator {
 public:
  // record_dense: build the dense solution (cubic pieces through CVODE's own
  // interpolant, `pieces` per step) for the accuracy comparison; off when timing.
  CvodeIntegrator(const IntegratorOptions& options, bool record_dense, int pieces = 4)
      : options_(options), record_dense_(record_dense), pieces_(pieces) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create");
    y_ = N_VNew_Serial(4, ctx_);
    dky_ = N_VNew_Serial(4, ctx_);
    for (int i = 0; i < 4; ++i) NV_Ith_S(y_, i) = 0.0;
    a_ = SUNDenseMatrix(4, 4, ctx_);
    ls_ = SUNLinSol_Dense(y_, a_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    Check(CVodeInit(mem_, &CvodeIntegrator::Rhs, 0.0, y_), "CVodeInit");
    Check(CVodeSStolerances(mem_, options.rtol, options.atol), "CVodeSStolerances");
    Check(CVodeSetLinearSolver(mem_, ls_, a_), "CVodeSetLinearSolver");
    Check(CVodeSetMaxNumSteps(mem_, options.max_steps), "CVodeSetMaxNumSteps");
    Check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    // Cubic through θ = 0, 1/3, 2/3, 1.
    Eigen::Matrix4d v;
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 4; ++k) v(i, k) = std::pow(i / 3.0, k);
    }
    vandermonde_inverse_ = v.inverse();
  }
  ~CvodeIntegrator() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(a_);
    N_VDestroy(y_);
    N_VDestroy(dky_);
    SUNContext_Free(&ctx_);
  }
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  // No state events: the benchmark cases have no β re-trigger.
  template <typename System, typename Event = NoEvent>
  AdvanceResult Advance(const System& system, double t_a, double t_b, int mode, Eigen::Matrix<double, 4, 1>* x,
                        DenseSolution<double, 4>* solution, SolverStats* stats, const Event& = Event()) {
    if (!std::is_same<Event, NoEvent>::value) throw std::logic_error("CvodeIntegrator: no event location");
    system_ = &system;
    rhs_ = [](const void* s, double t, const double* y, double* dy) {
      const Eigen::Map<const Eigen::Matrix<double, 4, 1>> ym(y);
      Eigen::Matrix<double, 4, 1> out;
      static_cast<const System*>(s)->Derivative(t, ym, &out);
      for (int i = 0; i < 4; ++i) dy[i] = out(i);
    };
    for (int i = 0; i < 4; ++i) NV_Ith_S(y_, i) = (*x)(i);
    Check(CVodeReInit(mem_, t_a, y_), "CVodeReInit");
    Check(CVodeSetStopTime(mem_, t_b), "CVodeSetStopTime");
    AdvanceResult result;
    double t = t_a;
    int flag = CV_SUCCESS;
    if (!record_dense_) {
      flag = CVode(mem_, t_b, y_, &t, CV_NORMAL);
    } else {
      while (t < t_b) {
        const double t_prev = t;
        flag = CVode(mem_, t_b, y_, &t, CV_ONE_STEP);
        if (flag < 0) break;
        AppendPieces(t_prev, t, mode, solution);
      }
    }
    long nst = 0, nfe = 0, nfe_ls = 0, nje = 0, nsetups = 0, netf = 0, ncfn = 0;
    CVodeGetNumSteps(mem_, &nst);
    CVodeGetNumRhsEvals(mem_, &nfe);
    CVodeGetNumLinRhsEvals(mem_, &nfe_ls);
    CVodeGetNumJacEvals(mem_, &nje);
    CVodeGetNumLinSolvSetups(mem_, &nsetups);
    CVodeGetNumErrTestFails(mem_, &netf);
    CVodeGetNumNonlinSolvConvFails(mem_, &ncfn);
    stats->accepted_steps += nst;
    stats->rejected_steps += netf + ncfn;
    stats->rhs_evaluations += nfe + nfe_ls;
    stats->jacobian_evaluations += nje;
    stats->lu_decompositions += nsetups;
    if (flag < 0) {
      result.status = flag == CV_TOO_MUCH_WORK   ? SolverStatus::kMaxSteps
                      : flag == CV_CONV_FAILURE ? SolverStatus::kNewtonFailure
                      : flag == CV_ERR_FAILURE  ? SolverStatus::kStepSizeUnderflow
                                                : SolverStatus::kInternalError;
      result.t = t;
      result.message = std::string("CVODE flag ") + std::to_string(flag);
      return result;
    }
    for (int i = 0; i < 4; ++i) (*x)(i) = NV_Ith_S(y_, i);
    result.t = t_b;
    return result;
  }

 private:
  static void Check(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string(what) + " failed: " + std::to_string(flag));
  }
  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<CvodeIntegrator*>(user);
    self->rhs_(self->system_, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    for (int i = 0; i < 4; ++i) {
      if (!std::isfinite(NV_Ith_S(ydot, i))) return 1;  // recoverable: CVODE cuts the step
    }
    return 0;
  }
  void AppendPieces(double t0, double t1, int mode, DenseSolution<double, 4>* solution) {
    for (int p = 0; p < pieces_; ++p) {
      const double a = t0 + (t1 - t0) * p / pieces_;
      const double b = p + 1 == pieces_ ? t1 : t0 + (t1 - t0) * (p + 1) / pieces_;
      Eigen::Matrix4d samples;  // row i: x at θ = i/3
      for (int i = 0; i < 4; ++i) {
        const double t = i == 3 ? b : a + (b - a) * i / 3.0;
        CVodeGetDky(mem_, t, 0, dky_);
        for (int k = 0; k < 4; ++k) samples(i, k) = NV_Ith_S(dky_, k);
      }
      Segment<double, 4> seg;
      seg.t0 = a;
      seg.h = b - a;
      seg.t_end = b;
      seg.mode = mode;
      seg.coeff = (vandermonde_inverse_ * samples).transpose();
      solution->segments.push_back(seg);
    }
  }

  IntegratorOptions options_;
  bool record_dense_;
  int pieces_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, dky_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  const void* system_ = nullptr;
  void (*rhs_)(const void*, double, const double*, double*) = nullptr;
  Eigen::Matrix4d vandermonde_inverse_;
};

// A closed-loop simulation through CVODE, as Simulate<double> does it with Radau.
inline SimulationResult<double> SimulateCvode(ModelType model, const ControllerParams<double>& controller,
                                              const ScenarioOptions& scenario, const SimulationOptions& options,
                                              CvodeIntegrator& integrator) {
  SimulationResult<double> result;
  ClosedLoop<double> loop(model, controller, scenario);
  RunClosedLoop(loop, options, integrator, &result);
  return result;
}

}  // namespace scaratune::bench
