// The C++ wrapper (taskspace.hpp) against the installed package: RAII handles, exceptions carrying the C API's
// message, the dynamics through views of std::vector / std::array (and std::span in C++20), identities between
// the dynamics functions, and retuning a controller in place. Prints "N passed, N failed"; exit 1 on a failure.
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>
#if __cplusplus >= 202002L
#include <span>
#endif

#include "taskspace.hpp"

namespace {

int passed = 0, failed = 0;

void check(bool ok, const std::string &what) {
    if (ok) {
        ++passed;
    } else {
        ++failed;
        std::fprintf(stderr, "FAIL %s\n", what.c_str());
    }
}

// Runs `f`, which must throw taskspace::Error with `status` and a message containing `needle`.
template <class F>
void expect_error(F f, TaskspaceStatus status, const std::string &needle, const std::string &what) {
    try {
        f();
        check(false, what + ": no exception");
    } catch (const taskspace::Error &e) {
        check(e.status() == status && std::string(e.what()).find(needle) != std::string::npos,
              what + ": got status " + std::to_string(e.status()) + " '" + e.what() + "'");
    }
}

double max_abs_diff(const std::vector<double> &a, const std::vector<double> &b) {
    double m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
    return m;
}

}  // namespace

int main() {
    const std::string models = TASKSPACE_MODELS_DIR;
    expect_error([&] { taskspace::Model::from_urdf_file(models + "/nothing.urdf"); }, TASKSPACE_STATUS_MODEL,
                 "nothing.urdf", "missing file");
    for (const auto &[file, frame] : {std::pair<std::string, std::string>{"sarcos_master_arm.urdf", "hand"},
                                      {"panda_arm7.urdf", "panda_hand_tcp"}}) {
        const taskspace::Model model = taskspace::Model::from_urdf_file(models + "/" + file);
        const std::size_t n = model.nv();
        check(n == 7 && model.joint_names().size() == 7, file + ": 7 joints");
        taskspace::Dynamics dyn(model);
        std::vector<double> q(n), v(n), tau(n), qdd(n), bias(n), g(n), back(n), mass(n * n), zero(n, 0.0);
        for (std::size_t i = 0; i < n; ++i) {
            auto [lower, upper] = model.joint_limits(i);
            q[i] = 0.5 * (lower + upper) + 0.2 * std::sin(1.3 * i);
            v[i] = 0.7 * std::cos(0.9 * i);
            tau[i] = 3.0 * std::sin(2.1 * i + 0.4);
        }
        // forward dynamics against M q̈ + C v + g = τ, and RNEA of its result
        dyn.aba(q, v, tau, qdd);
        dyn.crba(q, mass);
        dyn.bias_forces(q, v, bias);
        double residual = 0;
        for (std::size_t r = 0; r < n; ++r) {
            double row = bias[r] - tau[r];
            for (std::size_t c = 0; c < n; ++c) row += mass[r * n + c] * qdd[c];
            residual = std::max(residual, std::abs(row));
        }
        check(residual < 1e-9, file + ": M aba + bias = tau (" + std::to_string(residual) + ")");
        dyn.rnea(q, v, qdd, back);
        check(max_abs_diff(back, tau) < 1e-9, file + ": rnea(aba) = tau");
        dyn.gravity(q, g);
        dyn.bias_forces(q, zero, bias);
        check(max_abs_diff(g, bias) < 1e-12, file + ": gravity = bias at rest");
        // the Jacobian's linear rows against central differences of the frame placement
        const std::size_t hand = model.frame_index(frame);
        std::vector<double> jac(6 * n);
        dyn.frame_jacobian(hand, q, jac);
        double jac_error = 0;
        for (std::size_t c = 0; c < n; ++c) {
            std::array<double, 16> plus, minus;
            std::vector<double> qp = q, qm = q;
            qp[c] += 1e-6;
            qm[c] -= 1e-6;
            dyn.frame_placement(hand, qp, plus);
            dyn.frame_placement(hand, qm, minus);
            for (int r = 0; r < 3; ++r)
                jac_error = std::max(jac_error, std::abs((plus[4 * r + 3] - minus[4 * r + 3]) / 2e-6 - jac[r * n + c]));
        }
        check(jac_error < 1e-7, file + ": Jacobian = d placement / dq (" + std::to_string(jac_error) + ")");
        expect_error([&] { dyn.crba(q, back); }, TASKSPACE_STATUS_DIMENSION_MISMATCH, "expected 49", file + ": crba size");
        expect_error([&] { dyn.frame_jacobian(hand, q, jac, 3); }, TASKSPACE_STATUS_INVALID_ARGUMENT, "reference = 3",
                     file + ": reference");

        // every law steps; a controller built by number names its law
        std::array<double, 3> x_d{}, zero3{};
        std::array<double, 16> placement;
        dyn.frame_placement(hand, q, placement);
        x_d = {placement[3] + 0.01, placement[7], placement[11]};
        taskspace::Gains gains = taskspace::Gains::for_robot(model, q);  // derived for this arm, resting at q
        check(gains.kqd.size() == n && gains.q_rest == q, file + ": gains for robot");
        expect_error([&] { taskspace::Gains::for_robot(model, std::vector<double>(3, 0.0)); },
                     TASKSPACE_STATUS_DIMENSION_MISMATCH, "n = 3", file + ": gains for robot, wrong length");
        for (const std::string &law : taskspace::laws()) {
            taskspace::Controller c(model, law, taskspace::Task::position(frame), gains);
            c.step({q, v, x_d, zero3, zero3, 0.002}, tau);
            bool finite = true;
            for (double t : tau) finite = finite && std::isfinite(t);
            check(finite && c.law() == law, file + ": " + law);
        }
        check(taskspace::Controller(model, "6", taskspace::Task::position(frame), gains).law() == "khatib", "law by number");

        // retuning in place equals a fresh controller for a stateless law
        taskspace::Controller c(model, "dyn1", taskspace::Task::position(frame), gains);
        c.step({q, v, x_d, zero3, zero3, 0.002}, tau);
        taskspace::Gains stiffer = gains;
        stiffer.kp *= 2;
        stiffer.kqd[0] += 1;
        c.set_gains(stiffer);
        check(c.gains().kp == stiffer.kp && c.gains().kqd == stiffer.kqd, file + ": gains read back");
        std::vector<double> retuned(n), fresh(n);
        c.step({q, v, x_d, zero3, zero3, 0.002}, retuned);
        taskspace::Controller(model, "dyn1", taskspace::Task::position(frame), stiffer).step({q, v, x_d, zero3, zero3, 0.002}, fresh);
        check(retuned == fresh, file + ": set_gains = fresh controller (stateless law)");
        taskspace::Gains ragged = stiffer;
        ragged.q_rest.pop_back();  // the C API would read n doubles from it: the wrapper refuses
        expect_error([&] { c.set_gains(ragged); }, TASKSPACE_STATUS_DIMENSION_MISMATCH, "q_rest has 6 elements, kqd has 7",
                     file + ": ragged gains");
        expect_error([&] { taskspace::Controller(model, "dyn1", taskspace::Task::position(frame), ragged); },
                     TASKSPACE_STATUS_DIMENSION_MISMATCH, "q_rest has 6 elements", file + ": ragged gains, new");
        expect_error([&] { c.set_task(taskspace::Task::pose(frame)); }, TASKSPACE_STATUS_INVALID_ARGUMENT,
                     "build a new controller", file + ": task kind");
        c.set_task(taskspace::Task::position(frame, {0.0, 0.0, 0.1}));
        const std::vector<double> last_good = tau;
        expect_error([&] { c.step({q, v, x_d, zero3, zero3, -1.0}, tau); }, TASKSPACE_STATUS_INVALID_ARGUMENT, "dt = -1",
                     file + ": negative dt");
        check(tau == last_good, file + ": tau is left as it was after a failed step");
        check(c.try_step({q, std::vector<double>(3), x_d, zero3, zero3, 0.002}, tau) == TASKSPACE_STATUS_DIMENSION_MISMATCH &&
                  std::string(taskspace_last_error()).find("qdot has 3 elements") != std::string::npos,
              file + ": try_step status and message");
        expect_error([&] { taskspace::Controller(model, "acc3", taskspace::Task::position(frame)); }, TASKSPACE_STATUS_UNKNOWN_LAW,
                     "acc3", file + ": unknown law");
        std::vector<double> q_r(n);
        expect_error([&] { c.reference_posture(q_r); }, TASKSPACE_STATUS_INVALID_ARGUMENT, "keeps no reference posture",
                     file + ": reference posture");
#if __cplusplus >= 202002L
        // std::span and raw pointer + size views
        std::span<const double> qs(q);
        std::span<double> out(back);
        dyn.gravity(qs, out);
        check(max_abs_diff(back, g) == 0.0, file + ": std::span views");
#endif
        dyn.gravity({q.data(), q.size()}, {back.data(), back.size()});
        check(max_abs_diff(back, g) == 0.0, file + ": pointer + size views");

        // a step with the caller's terms (the model's own: the same torque); a geared model's M
        std::vector<double> own(n), given(n), terms_bias(n), jac_rows(6 * n);
        std::array<double, 6> accel;
        std::array<double, 3> x{placement[3], placement[7], placement[11]};
        dyn.crba(q, mass);
        dyn.bias_forces(q, v, terms_bias);
        dyn.frame_jacobian(hand, q, jac_rows);
        dyn.frame_bias_acceleration(hand, q, v, accel);
        taskspace::Controller k(model, "khatib", taskspace::Task::position(frame), gains);
        k.step({q, v, x_d, zero3, zero3, 0.002}, own);
        k.step({q, v, x_d, zero3, zero3, 0.002},
               taskspace::DynamicsTerms{mass, terms_bias, x, {jac_rows.data(), 3 * n}, {accel.data(), 3}}, given);
        check(max_abs_diff(own, given) < 1e-9, file + ": the model's terms give the model's torque");
        expect_error([&] { k.step({q, v, x_d, zero3, zero3, 0.002}, taskspace::DynamicsTerms{mass, terms_bias, x, jac_rows, {accel.data(), 3}}, given); },
                     TASKSPACE_STATUS_DIMENSION_MISMATCH, "terms.jacobian has 42 elements, expected 21", file + ": terms size");
        std::vector<double> armature(n, 0.1), geared_mass(n * n);
        const taskspace::Model geared = model.with_armature(armature);
        check(geared.armature() == armature && model.armature() == std::vector<double>(n, 0.0), file + ": armature read back");
        taskspace::Dynamics(geared).crba(q, geared_mass);
        check(std::abs(geared_mass[0] - mass[0] - 0.1) < 1e-12 && geared_mass[1] == mass[1], file + ": armature on M's diagonal");
    }
    std::printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
