// The C++17 wrapper of the taskspace C API (taskspace.h): header-only, RAII handles, exceptions carrying the C
// API's message, and buffers as pointer + size views that accept std::vector, std::array, C arrays, std::span
// (C++20) and anything with data() and size() (an Eigen vector or a column-major/row-major map's storage).
//
//     taskspace::Model model = taskspace::Model::from_urdf_file("models/sarcos_master_arm.urdf");
//     taskspace::Controller ctrl(model, "khatib", taskspace::Task::position("hand"));
//     ctrl.step({q, qdot, x_d, xdot_d, xddot_d, 0.002}, tau);      // throws taskspace::Error on bad input
//     TaskspaceStatus s = ctrl.try_step({...}, tau);              // or: no exceptions in the real-time path
//
// The success path of step, try_step and every Dynamics function allocates nothing. Thread-safety is the C
// API's: a Model may be shared between threads; a Dynamics or a Controller is used by one thread at a time.
#ifndef TASKSPACE_HPP
#define TASKSPACE_HPP

#include <array>
#include <cstddef>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#if __cplusplus >= 202002L && __has_include(<span>)
#include <span>
#endif

#include "taskspace.h"

namespace taskspace {

/// A failed call: the C API's status and its message (which names the function and the argument).
class Error : public std::runtime_error {
public:
    Error(TaskspaceStatus status, const char *message) : std::runtime_error(message), status_(status) {}
    TaskspaceStatus status() const noexcept { return status_; }

private:
    TaskspaceStatus status_;
};

namespace detail {
inline void check(TaskspaceStatus status) {
    if (status != TASKSPACE_STATUS_OK) throw Error(status, taskspace_last_error());
}
}  // namespace detail

/// A read-only view of contiguous doubles (no copy, no ownership).
struct In {
    const double *data = nullptr;
    std::size_t size = 0;
    In() = default;
    In(const double *d, std::size_t n) : data(d), size(n) {}
    template <class Container, class = decltype(std::data(std::declval<const Container &>()))>
    In(const Container &c) : data(std::data(c)), size(std::size(c)) {}
};

/// A writable view of contiguous doubles.
struct Out {
    double *data = nullptr;
    std::size_t size = 0;
    Out(double *d, std::size_t n) : data(d), size(n) {}
    template <class Container, class = decltype(std::data(std::declval<Container &>()))>
    Out(Container &c) : data(std::data(c)), size(std::size(c)) {}
};

/// A robot model loaded from a URDF; immutable, shareable between threads, movable.
class Model {
public:
    static Model from_urdf_file(const std::string &path) {
        TaskspaceModel *m = nullptr;
        detail::check(taskspace_model_from_urdf_file(path.c_str(), &m));
        return Model(m);
    }
    static Model from_urdf_string(const std::string &urdf) {
        TaskspaceModel *m = nullptr;
        detail::check(taskspace_model_from_urdf_string(urdf.c_str(), &m));
        return Model(m);
    }
    /// Joints n.
    std::size_t nv() const {
        std::size_t n = 0;
        detail::check(taskspace_model_nv(get(), &n));
        return n;
    }
    /// The joint names in q order.
    std::vector<std::string> joint_names() const {
        std::vector<std::string> names;
        for (std::size_t i = 0, n = nv(); i < n; ++i) {
            const char *name = nullptr;
            detail::check(taskspace_model_joint_name(get(), i, &name));
            names.emplace_back(name);
        }
        return names;
    }
    /// The position limits {lower, upper} of joint i.
    std::pair<double, double> joint_limits(std::size_t i) const {
        std::pair<double, double> limits;
        detail::check(taskspace_model_joint_limits(get(), i, &limits.first, &limits.second));
        return limits;
    }
    /// A new model with the rotor inertias `armature` (n, q order, each finite and >= 0), added to M's diagonal.
    Model with_armature(In armature) const {
        TaskspaceModel *m = nullptr;
        detail::check(taskspace_model_with_armature(get(), armature.data, armature.size, &m));
        return Model(m);
    }
    /// The rotor inertias (n; zero for a model from a URDF).
    std::vector<double> armature() const {
        std::vector<double> a(nv());
        detail::check(taskspace_model_armature(get(), a.data(), a.size()));
        return a;
    }
    /// The index of a frame (URDF link) for the Dynamics frame functions.
    std::size_t frame_index(const std::string &name) const {
        std::size_t index = 0;
        detail::check(taskspace_model_frame_index(get(), name.c_str(), &index));
        return index;
    }
    const TaskspaceModel *get() const noexcept { return handle_.get(); }

private:
    struct Free {
        void operator()(TaskspaceModel *m) const noexcept { taskspace_model_free(m); }
    };
    explicit Model(TaskspaceModel *m) : handle_(m) {}
    std::unique_ptr<TaskspaceModel, Free> handle_;
};

/// The dynamics of a model on a preallocated workspace (one thread at a time). Results go into `out`, whose
/// size is checked (n, n * n, 16, 6 * n or 6; matrices row-major).
class Dynamics {
public:
    explicit Dynamics(const Model &model) {
        TaskspaceDynamics *d = nullptr;
        detail::check(taskspace_dynamics_new(model.get(), &d));
        handle_.reset(d);
    }
    /// out = M(q) a + C(q, v) v + g(q).
    void rnea(In q, In v, In a, Out out) {
        detail::check(taskspace_rnea(get(), q.data, q.size, v.data, v.size, a.data, a.size, out.data, out.size));
    }
    /// out = C(q, v) v + g(q).
    void bias_forces(In q, In v, Out out) {
        detail::check(taskspace_bias_forces(get(), q.data, q.size, v.data, v.size, out.data, out.size));
    }
    /// out = g(q).
    void gravity(In q, Out out) { detail::check(taskspace_gravity(get(), q.data, q.size, out.data, out.size)); }
    /// out = q̈ = M⁻¹ (τ - C v - g) (ABA).
    void aba(In q, In v, In tau, Out out) {
        detail::check(taskspace_aba(get(), q.data, q.size, v.data, v.size, tau.data, tau.size, out.data, out.size));
    }
    /// out = M(q), n x n.
    void crba(In q, Out out) { detail::check(taskspace_crba(get(), q.data, q.size, out.data, out.size)); }
    /// out = the frame's 4 x 4 world placement, row-major.
    void frame_placement(std::size_t frame, In q, Out out) {
        detail::check(taskspace_frame_placement(get(), frame, q.data, q.size, out.data, out.size));
    }
    /// out = the frame origin's 6 x n Jacobian [linear; angular], row-major.
    void frame_jacobian(std::size_t frame, In q, Out out, int reference = TASKSPACE_JACOBIAN_WORLD_ALIGNED) {
        detail::check(taskspace_frame_jacobian(get(), frame, reference, q.data, q.size, out.data, out.size));
    }
    /// out = J̇ q̇ of the frame origin (6, world axes).
    void frame_bias_acceleration(std::size_t frame, In q, In v, Out out) {
        detail::check(taskspace_frame_bias_acceleration(get(), frame, q.data, q.size, v.data, v.size, out.data, out.size));
    }
    TaskspaceDynamics *get() const noexcept { return handle_.get(); }

private:
    struct Free {
        void operator()(TaskspaceDynamics *d) const noexcept { taskspace_dynamics_free(d); }
    };
    std::unique_ptr<TaskspaceDynamics, Free> handle_;
};

/// What a controller controls: the position of a point on a frame, or the pose of a frame.
struct Task {
    int kind = TASKSPACE_TASK_POSITION;
    std::string frame;
    std::array<double, 3> offset{};
    static Task position(std::string frame, std::array<double, 3> offset = {}) {
        return Task{TASKSPACE_TASK_POSITION, std::move(frame), offset};
    }
    static Task pose(std::string frame) { return Task{TASKSPACE_TASK_POSE, std::move(frame), {}}; }
    TaskspaceTask c() const noexcept { return TaskspaceTask{kind, frame.c_str(), {offset[0], offset[1], offset[2]}}; }
};

/// The gains of all eight laws with owned per-joint vectors (see the Rust `Gains` for meanings and defaults).
struct Gains {
    double kp = 0, kd = 0, kp_orientation = 0, kd_orientation = 0, alpha = 0;
    std::vector<double> kqd, kqp, kw, q_rest, kn;
    int hsu_pinv_rate = TASKSPACE_PINV_RATE_ANALYTIC;
    TaskspaceRegularization regularization{};

    /// The defaults of the 7-joint default arm.
    static Gains defaults() {
        TaskspaceGains g;
        detail::check(taskspace_gains_default(&g));
        return from_c(g);
    }
    /// Gains derived for `model` resting at `q_rest` (taskspace_gains_for_robot): use these for any other arm.
    static Gains for_robot(const Model &model, In q_rest) {
        std::vector<double> storage(5 * q_rest.size);
        TaskspaceGains g;
        detail::check(taskspace_gains_for_robot(model.get(), q_rest.data, q_rest.size, storage.data(), storage.size(), &g));
        return from_c(g);
    }
    static Gains from_c(const TaskspaceGains &g) {
        auto v = [&](const double *p) { return std::vector<double>(p, p + g.n); };
        return Gains{g.kp, g.kd, g.kp_orientation, g.kd_orientation, g.alpha, v(g.kqd), v(g.kqp), v(g.kw),
                     v(g.q_rest), v(g.kn), g.hsu_pinv_rate, g.regularization};
    }
    /// A C view pointing into this object's vectors (valid while it lives unchanged). `n` is the length of kqd,
    /// which the C API checks against the model; the C API reads `n` doubles from every vector, so a vector of
    /// another length throws Error (TASKSPACE_STATUS_DIMENSION_MISMATCH) here instead.
    TaskspaceGains c() const {
        const std::pair<const char *, const std::vector<double> *> others[] = {
            {"kqp", &kqp}, {"kw", &kw}, {"q_rest", &q_rest}, {"kn", &kn}};
        for (const auto &[name, v] : others) {
            if (v->size() != kqd.size())
                throw Error(TASKSPACE_STATUS_DIMENSION_MISMATCH,
                            ("taskspace::Gains: " + std::string(name) + " has " + std::to_string(v->size()) +
                             " elements, kqd has " + std::to_string(kqd.size()))
                                .c_str());
        }
        return TaskspaceGains{kp, kd, kp_orientation, kd_orientation, alpha, kqd.size(), kqd.data(), kqp.data(),
                              kw.data(), q_rest.data(), kn.data(), hsu_pinv_rate, regularization};
    }
};

/// One sampling instant's input; `feedback_x`, `feedback_xdot` empty for none.
struct StepInput {
    In q, qdot, x_d, xdot_d, xddot_d;
    double dt = 0;
    In feedback_x{}, feedback_xdot{};
    TaskspaceStepInput c() const noexcept {
        return TaskspaceStepInput{q.data,       q.size,       qdot.data,         qdot.size,         x_d.data,
                                  x_d.size,     xdot_d.data,  xdot_d.size,       xddot_d.data,      xddot_d.size,
                                  dt,           feedback_x.data, feedback_x.size, feedback_xdot.data, feedback_xdot.size};
    }
};

/// The caller's dynamics and task kinematics for the measured state (matrices row-major, as MuJoCo's
/// mj_fullM output); `jdot` empty unless law 3 (hsu) uses the analytic J̇†.
struct DynamicsTerms {
    In mass_matrix, bias, x, jacobian, jdot_qdot;
    In jdot{};
    TaskspaceDynamicsTerms c() const noexcept {
        return TaskspaceDynamicsTerms{mass_matrix.data, mass_matrix.size, bias.data,      bias.size,
                                      x.data,           x.size,           jacobian.data,  jacobian.size,
                                      jdot_qdot.data,   jdot_qdot.size,   jdot.data,      jdot.size};
    }
};

/// One of the eight laws with its own copy of the model (one thread at a time).
class Controller {
public:
    /// `law`: a short name (vel-int, vel, hsu, acc1, acc2, khatib, dyn1, dyn2) or the paper's number; `gains_json`
    /// a JSON object of Gains fields ("" for the defaults).
    Controller(const Model &model, const std::string &law, const Task &task, const std::string &gains_json = "") {
        TaskspaceController *c = nullptr;
        TaskspaceTask t = task.c();
        detail::check(taskspace_controller_new(model.get(), law.c_str(), &t, gains_json.empty() ? nullptr : gains_json.c_str(), &c));
        handle_.reset(c);
    }
    Controller(const Model &model, const std::string &law, const Task &task, const Gains &gains) {
        TaskspaceController *c = nullptr;
        TaskspaceTask t = task.c();
        TaskspaceGains g = gains.c();
        detail::check(taskspace_controller_new_with_gains(model.get(), law.c_str(), &t, &g, &c));
        handle_.reset(c);
    }
    /// The torques of one step into tau (n); throws Error on bad input (tau is then left as it was).
    void step(const StepInput &input, Out tau) { detail::check(try_step(input, tau)); }
    /// As step, without exceptions: the status (the message is taskspace_last_error()).
    TaskspaceStatus try_step(const StepInput &input, Out tau) noexcept {
        TaskspaceStepInput in = input.c();
        return taskspace_controller_step(get(), &in, tau.data, tau.size);
    }
    /// A step with the caller's M, bias forces, x, J and J̇q̇ instead of the controller's model (not law 1).
    void step(const StepInput &input, const DynamicsTerms &terms, Out tau) { detail::check(try_step(input, terms, tau)); }
    TaskspaceStatus try_step(const StepInput &input, const DynamicsTerms &terms, Out tau) noexcept {
        TaskspaceStepInput in = input.c();
        TaskspaceDynamicsTerms t = terms.c();
        return taskspace_controller_step_with_terms(get(), &in, &t, tau.data, tau.size);
    }
    void reset() { detail::check(taskspace_controller_reset(get())); }
    void reset_to(In q) { detail::check(taskspace_controller_reset_to(get(), q.data, q.size)); }
    /// New gains in place, keeping the law's state (no allocation in the C API).
    void set_gains(const Gains &gains) {
        TaskspaceGains g = gains.c();
        detail::check(taskspace_controller_set_gains(get(), &g));
    }
    void set_gains_json(const std::string &json) { detail::check(taskspace_controller_set_gains_json(get(), json.c_str())); }
    Gains gains() const {
        TaskspaceGains g;
        detail::check(taskspace_controller_gains(get(), &g));
        return Gains::from_c(g);
    }
    /// Another frame or point of the same kind, in place.
    void set_task(const Task &task) {
        TaskspaceTask t = task.c();
        detail::check(taskspace_controller_set_task(get(), &t));
    }
    TaskspaceDimensions dimensions() const {
        TaskspaceDimensions d;
        detail::check(taskspace_controller_dimensions(get(), &d));
        return d;
    }
    std::string law() const {
        const char *name = nullptr;
        detail::check(taskspace_controller_law(get(), &name));
        return name;
    }
    /// e = x_d - x of the last step (m).
    void task_error(Out e) const { detail::check(taskspace_controller_task_error(get(), e.data, e.size)); }
    TaskspaceStepReport report() const {
        TaskspaceStepReport r;
        detail::check(taskspace_controller_report(get(), &r));
        return r;
    }
    /// Law 1's q_r (n); throws for the other laws.
    void reference_posture(Out q_r) const {
        detail::check(taskspace_controller_reference_posture(get(), q_r.data, q_r.size));
    }
    TaskspaceController *get() const noexcept { return handle_.get(); }

private:
    struct Free {
        void operator()(TaskspaceController *c) const noexcept { taskspace_controller_free(c); }
    };
    std::unique_ptr<TaskspaceController, Free> handle_;
};

/// The eight laws' short names in the paper's order.
inline std::vector<std::string> laws() {
    std::vector<std::string> names;
    for (std::size_t i = 0; i < 8; ++i) {
        const char *name = nullptr;
        detail::check(taskspace_law_name(i, &name));
        names.emplace_back(name);
    }
    return names;
}

}  // namespace taskspace

#endif  // TASKSPACE_HPP
