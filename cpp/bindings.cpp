// pybind11 module sphtest._engine: translation only, no physics. Particle
// arrays are exposed as numpy views of the engine's own buffers (internal,
// cell-sorted order; `iorder` maps back to the input order).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "hydro/kernels.hpp"
#include "integrate/simulation.hpp"

namespace py = pybind11;
using namespace sph;

namespace {

template <typename T>
py::array view(T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t s = sizeof(T);
  for (int k = (int)shape.size() - 1; k >= 0; --k) { strides[k] = s; s *= shape[k]; }
  return py::array(py::dtype::of<T>(), shape, strides, data, owner);
}

void add_totals(py::dict& d, const Totals& t) {
  auto vec3 = [](const double* v) { return std::vector<double>(v, v + 3); };
  d["kinetic"] = t.kinetic;
  d["thermal"] = t.thermal;
  d["momentum"] = vec3(t.momentum);
  d["angular_momentum"] = vec3(t.angular_momentum);
  d["force"] = vec3(t.force);
  d["virial"] = t.virial;
}

py::dict stats_dict(const StepStats& st) {
  py::dict d;
  d["time"] = st.time;
  d["dt_min"] = st.dt_min;
  d["dt_max"] = st.dt_max;
  d["substeps"] = st.substeps;
  d["rung_histogram"] = st.rung_histogram;
  d["density_interactions"] = st.density_interactions;
  d["force_interactions"] = st.force_interactions;
  d["particle_updates"] = st.particle_updates;
  d["threads"] = st.threads;
  d["pinned"] = st.pinned;
  py::dict phases;
  for (int k = 0; k < PHASE_COUNT; ++k) phases[PHASE_NAMES[k]] = st.phase_seconds[k];
  d["phase_seconds"] = phases;
  add_totals(d, st.totals);
  return d;
}

using Radii = py::array_t<double, py::array::c_style | py::array::forcecast>;

// W or dW/dr of each radius in r, as an array of r's shape.
template <typename F>
py::array_t<double> of_each_radius(const Radii& r, F f) {
  py::array_t<double> out(r.request().shape);
  double* op = static_cast<double*>(out.request().ptr);
  const double* ip = r.data();
  for (py::ssize_t i = 0; i < r.size(); ++i) op[i] = f(ip[i]);
  return out;
}

void bind_kernels(py::module_& m) {
  m.def("kernel_w", [](int type, int dim, const Radii& r, double H) {
    const Kernel K(type, dim);
    return of_each_radius(r, [&](double x) { return K.W(x, H); });
  }, py::arg("type"), py::arg("dim"), py::arg("r"), py::arg("H"), "W(r, H) with support radius H = fBall");
  m.def("kernel_dwdr", [](int type, int dim, const Radii& r, double H) {
    const Kernel K(type, dim);
    return of_each_radius(r, [&](double x) { return K.dWdr(x, H); });
  }, py::arg("type"), py::arg("dim"), py::arg("r"), py::arg("H"));
  m.def("kernel_norm", &kernel_norm, py::arg("type"), py::arg("dim"));
}

void bind_config(py::module_& m) {
  py::class_<Config>(m, "Config")
      .def(py::init<>())
      .def_readwrite("dim", &Config::dim)
      .def_property("box", [](const Config& c) { return std::vector<double>(c.box, c.box + 3); },
                    [](Config& c, std::vector<double> b) {
                      if (b.size() != 3) throw std::invalid_argument("box needs 3 lengths");
                      for (int k = 0; k < 3; ++k) c.box[k] = b[k];
                    })
      .def_readwrite("kernel", &Config::kernel)
      .def_readwrite("n_smooth", &Config::n_smooth)
      .def_readwrite("alpha", &Config::alpha)
      .def_readwrite("beta", &Config::beta)
      .def_readwrite("gamma", &Config::gamma)
      .def_readwrite("eta_courant", &Config::eta_courant)
      .def_readwrite("eta_accel", &Config::eta_accel)
      .def_readwrite("courant_step", &Config::courant_step)
      .def_readwrite("accel_step", &Config::accel_step)
      .def_readwrite("rung_limiter", &Config::rung_limiter)
      .def_readwrite("pkdgrav_steps", &Config::pkdgrav_steps)
      .def_readwrite("max_rung", &Config::max_rung)
      .def_readwrite("velocity_damper", &Config::velocity_damper)
      .def_readwrite("isentropic", &Config::isentropic)
      .def_readwrite("balsara", &Config::balsara)
      .def_readwrite("conductivity", &Config::conductivity)
      .def_readwrite("ball_size_limit", &Config::ball_size_limit)
      .def_readwrite("density_tol", &Config::density_tol)
      .def_readwrite("max_substeps", &Config::max_substeps)
      .def_readwrite("keep_step_start", &Config::keep_step_start)
      .def_readwrite("threads", &Config::threads)
      .def_readwrite("pin_threads", &Config::pin_threads)
      .def_readwrite("simd", &Config::simd)
      .def_readwrite("lazy_drift", &Config::lazy_drift)
      .def_readwrite("symmetric_forces", &Config::symmetric_forces)
      .def_readwrite("cell_skin", &Config::cell_skin);
}

// One base step with Python's signals (and stop(), if given) polled between substeps.
py::dict step_polling(Simulation& s, double dDelta, py::object stop) {
  // Between substeps: Python's signal handlers run (a Ctrl-C's KeyboardInterrupt,
  // or a handler of the caller's), then stop() if given and the step's start is
  // kept (without it a stop waits for the step's end, where the caller asks again).
  // A stop ends the step, restored to its start; an exception ends it as well
  // (mid-step without a kept start) and is raised here.
  std::unique_ptr<py::error_already_set> raised;
  const bool undoable = s.config().keep_step_start;
  s.interrupted = [&]() {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      return undoable && !stop.is_none() && stop().cast<bool>();
    } catch (py::error_already_set& err) {
      raised = std::make_unique<py::error_already_set>(std::move(err));
      return true;
    }
  };
  StepStats st;
  try {
    py::gil_scoped_release release;
    st = s.step(dDelta);
  } catch (const StepInterrupted&) {
    s.interrupted = nullptr;
    if (raised) throw *raised;
    throw;
  } catch (...) {
    s.interrupted = nullptr;
    throw;
  }
  s.interrupted = nullptr;
  return stats_dict(st);
}

void bind_simulation(py::module_& m) {
  py::class_<Simulation>(m, "Simulation")
      .def(py::init([](const Vec3Array& pos, const Vec3Array& vel, const ScalarArray& mass, const ScalarArray& u,
                       const Config& cfg, double time) { return new Simulation(pos, vel, mass, u, cfg, time); }),
           py::arg("pos"), py::arg("vel"), py::arg("mass"), py::arg("u"), py::arg("config"), py::arg("time") = 0.0)
      .def("compute_density", &Simulation::compute_density, py::call_guard<py::gil_scoped_release>())
      .def("compute_forces", &Simulation::compute_forces, py::call_guard<py::gil_scoped_release>())
      .def("step", &step_polling, py::arg("dDelta"), py::arg("stop") = py::none())
      .def("marked_for", &Simulation::marked_for, py::arg("active"))
      .def("set_u", &Simulation::set_u, py::arg("u"))
      .def("set_vel", &Simulation::set_vel, py::arg("vel"))
      .def("totals", [](const Simulation& s) {
             py::dict d;
             add_totals(d, s.totals());
             return d;
           })
      .def("restore", &Simulation::restore, py::arg("time"), py::arg("steps"))
      .def_property_readonly("time", &Simulation::time)
      .def_property_readonly("steps_done", &Simulation::steps_done)
      .def_property_readonly("n", [](Simulation& s) { return s.particles().size(); })
      .def_readonly("density_interactions", &Simulation::density_interactions)
      .def_readonly("force_interactions", &Simulation::force_interactions)
      .def_readonly("symmetric_force_passes", &Simulation::symmetric_force_passes)
      .def_readonly("symmetric_three_colour_passes", &Simulation::symmetric_three_colour_passes)
      .def_readonly("symmetric_tail_particles", &Simulation::symmetric_tail_particles)
      .def_readonly("particle_updates", &Simulation::particle_updates)
      .def_property_readonly("drift_walks", &Simulation::drift_walks)
      .def("force_plan_unordered_conflicts", [](const Simulation& s) { return s.force_blocks().unordered_conflicts(); },
           "ForceBlocks::unordered_conflicts of the symmetric pass's last usable plan (-1: none yet)")
#define VEC3(name) .def_property_readonly(#name, [](py::object self) { \
        Simulation& s = self.cast<Simulation&>(); auto& a = s.particles().name; \
        return view<double>(a.data(), {(py::ssize_t)a.rows(), 3}, self); })
#define SCALAR_AS(pyname, name) .def_property_readonly(pyname, [](py::object self) { \
        Simulation& s = self.cast<Simulation&>(); auto& a = s.particles().name; \
        return view(a.data(), {(py::ssize_t)a.size()}, self); })
#define SCALAR(name) SCALAR_AS(#name, name)
      VEC3(pos) VEC3(vel) VEC3(acc)
      SCALAR(mass) SCALAR(u) SCALAR(rho) SCALAR(fball) SCALAR(omega)
      SCALAR(divv) SCALAR(curlv) SCALAR_AS("dent", dthermal) SCALAR_AS("ent", thermal) SCALAR(dt_courant) SCALAR(dt_accel)
      SCALAR(rung) SCALAR(iorder)
      // Functions of the arrays above, not stored: each read computes a fresh copy.
      .def_property_readonly("pressure", [](const Simulation& s) { return s.thermo(Simulation::Thermo::PRESSURE); })
      .def_property_readonly("sound", [](const Simulation& s) { return s.thermo(Simulation::Thermo::SOUND); })
      .def_property_readonly("balsara", [](const Simulation& s) { return s.thermo(Simulation::Thermo::BALSARA); });
#undef VEC3
#undef SCALAR
#undef SCALAR_AS
}

}  // namespace

PYBIND11_MODULE(_engine, m) {
  m.doc() = "sphtest's compiled SPH engine";
  py::register_exception<SimulationFault>(m, "SimulationFault", PyExc_RuntimeError);
  py::register_exception<StepInterrupted>(m, "StepInterrupted", PyExc_RuntimeError);
#ifdef _OPENMP
  m.attr("openmp") = true;
#else
  m.attr("openmp") = false;
#endif
  bind_kernels(m);
  bind_config(m);
  bind_simulation(m);
}
