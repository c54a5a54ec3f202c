// A fixed-rate control loop in C++ on the taskspace C API: one of the eight laws tracks the paper's figure-8
// with the hand of an arm simulated by a minimal plant of its own (RK4 on the C API's forward dynamics, ABA),
// then prints the RMS task error and the loop's worst-case step times.
//
//     figure8_loop [--law khatib] [--urdf FILE --frame LINK --rest q1,...,qn] [--rate 500] [--period 4]
//                  [--cycles 1] [--substeps 4] [--gains JSON] [--free-run] [--max-rms METRES]
//
// The loop runs in real time (sleep_until the next period) unless --free-run. The controller has an exact model
// (the plant's), so the error is what the law and the 500 Hz zero-order hold leave. The figure-8 is the one of
// the Rust experiments (crates/sim/src/trajectory.rs): 0.2 m x 0.1 m in the x-z plane through the hand's rest
// position, its phase ramped up over the first period (not measured), then `cycles` measured cycles. With
// --max-rms the program fails (exit 1) if the RMS error exceeds it: the test suite's check. The gains are the
// default arm's own, or, with --urdf, derived for that arm at --rest (taskspace_gains_for_robot), or --gains.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "taskspace.hpp"

#ifndef TASKSPACE_DEFAULT_URDF
#define TASKSPACE_DEFAULT_URDF "models/sarcos_master_arm.urdf"
#endif

namespace {

struct Options {
    std::string law = "khatib";
    std::string urdf = TASKSPACE_DEFAULT_URDF;
    std::string frame = "hand";
    std::vector<double> rest = {0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0};
    std::string gains_json;
    double rate = 500.0, period = 4.0, max_rms = -1.0;
    int cycles = 1, substeps = 4;
    bool free_run = false;
    bool other_arm = false;  // --urdf given: gains derived for that arm, not the default arm's
};

std::vector<double> parse_list(const std::string &text) {
    std::vector<double> values;
    std::stringstream ss(text);
    for (std::string item; std::getline(ss, item, ',');) values.push_back(std::stod(item));
    return values;
}

Options parse(int argc, char **argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
            return argv[++i];
        };
        if (a == "--law") o.law = value();
        else if (a == "--urdf") o.urdf = value(), o.other_arm = true;
        else if (a == "--frame") o.frame = value();
        else if (a == "--rest") o.rest = parse_list(value());
        else if (a == "--gains") o.gains_json = value();
        else if (a == "--rate") o.rate = std::stod(value());
        else if (a == "--period") o.period = std::stod(value());
        else if (a == "--cycles") o.cycles = std::stoi(value());
        else if (a == "--substeps") o.substeps = std::stoi(value());
        else if (a == "--max-rms") o.max_rms = std::stod(value());
        else if (a == "--free-run") o.free_run = true;
        else throw std::invalid_argument("unknown option " + a + " (see the comment at the top of figure8_loop.cpp)");
    }
    if (!(o.rate > 0) || !(o.period > 0) || o.cycles < 1 || o.substeps < 1)
        throw std::invalid_argument("--rate, --period, --cycles and --substeps must be positive");
    return o;
}

// The figure-8 p = x0 + a sin θ h + b sin 2θ v with the phase ramped by a quintic smoothstep over the first
// period (crates/sim/src/trajectory.rs), h = x, v = z.
struct Figure8 {
    std::array<double, 3> x0;
    double a = 0.1, b = 0.05, period;
    void sample(double t, double *x, double *xd, double *xdd) const {
        const double pi = 3.14159265358979323846, omega = 2.0 * pi / period;
        double th, w, dw;
        if (t <= 0.0) {
            th = w = dw = 0.0;
        } else if (t < period) {
            double s = t / period, s2 = s * s, s3 = s2 * s;
            th = omega * period * (2.5 * s2 * s2 - 3.0 * s2 * s3 + s3 * s3);
            w = omega * (10.0 * s3 - 15.0 * s2 * s2 + 6.0 * s2 * s3);
            dw = omega / period * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2);
        } else {
            th = pi + omega * (t - period);
            w = omega;
            dw = 0.0;
        }
        double s1 = std::sin(th), c1 = std::cos(th), s2 = std::sin(2 * th), c2 = std::cos(2 * th);
        x[0] = x0[0] + a * s1, x[1] = x0[1], x[2] = x0[2] + b * s2;
        xd[0] = a * c1 * w, xd[1] = 0.0, xd[2] = 2 * b * c2 * w;
        xdd[0] = a * (-s1 * w * w + c1 * dw), xdd[1] = 0.0, xdd[2] = 2 * b * (-2 * s2 * w * w + c2 * dw);
    }
};

// The plant: q̈ = ABA(q, q̇, τ), τ held over the control period, classic RK4 in `substeps` steps.
struct Plant {
    taskspace::Dynamics dynamics;
    std::vector<double> q, v, k_q[4], k_v[4], q_tmp, v_tmp;
    Plant(const taskspace::Model &model, std::vector<double> q0)
        : dynamics(model), q(std::move(q0)), v(q.size(), 0.0), q_tmp(q.size()), v_tmp(q.size()) {
        for (auto &k : k_q) k.resize(q.size());
        for (auto &k : k_v) k.resize(q.size());
    }
    void advance(const std::vector<double> &tau, double dt, int substeps) {
        const double h = dt / substeps, weights[4] = {0.0, 0.5, 0.5, 1.0};
        const std::size_t n = q.size();
        for (int s = 0; s < substeps; ++s) {
            for (int stage = 0; stage < 4; ++stage) {
                for (std::size_t i = 0; i < n; ++i) {
                    double c = stage == 0 ? 0.0 : weights[stage] * h;
                    q_tmp[i] = q[i] + (stage == 0 ? 0.0 : c * k_q[stage - 1][i]);
                    v_tmp[i] = v[i] + (stage == 0 ? 0.0 : c * k_v[stage - 1][i]);
                }
                k_q[stage] = v_tmp;
                dynamics.aba(q_tmp, v_tmp, tau, k_v[stage]);
            }
            for (std::size_t i = 0; i < n; ++i) {
                q[i] += h / 6.0 * (k_q[0][i] + 2 * k_q[1][i] + 2 * k_q[2][i] + k_q[3][i]);
                v[i] += h / 6.0 * (k_v[0][i] + 2 * k_v[1][i] + 2 * k_v[2][i] + k_v[3][i]);
            }
        }
    }
};

}  // namespace

int main(int argc, char **argv) {
    using clock = std::chrono::steady_clock;
    try {
        const Options o = parse(argc, argv);
        const taskspace::Model model = taskspace::Model::from_urdf_file(o.urdf);
        const std::size_t n = model.nv();
        if (o.rest.size() != n)
            throw std::invalid_argument("--rest has " + std::to_string(o.rest.size()) + " values, the arm has " +
                                        std::to_string(n) + " joints");
        const taskspace::Task task = taskspace::Task::position(o.frame);
        taskspace::Controller controller = o.gains_json.empty()
            ? taskspace::Controller(model, o.law, task, [&] {
                  // The default arm's own gains, or gains derived for the arm of --urdf at --rest
                  return o.other_arm ? taskspace::Gains::for_robot(model, o.rest) : [&] {
                      taskspace::Gains g = taskspace::Gains::defaults();
                      g.q_rest = o.rest;
                      return g;
                  }();
              }())
            : taskspace::Controller(model, o.law, task, o.gains_json);

        Plant plant(model, o.rest);
        taskspace::Dynamics kinematics(model);
        const std::size_t hand = model.frame_index(o.frame);
        std::array<double, 16> placement;
        kinematics.frame_placement(hand, plant.q, placement);
        const Figure8 figure{{placement[3], placement[7], placement[11]}, 0.1, 0.05, o.period};

        const double dt = 1.0 / o.rate;
        const long steps = std::lround(o.period * (1 + o.cycles) * o.rate);
        std::vector<double> tau(n, 0.0);
        std::array<double, 3> x_d, xdot_d, xddot_d;
        double sum_sq = 0.0, max_error = 0.0;
        long measured = 0;
        double worst_step = 0.0, total_step = 0.0, worst_iteration = 0.0, worst_lateness = 0.0;
        const auto start = clock::now();
        for (long k = 0; k < steps; ++k) {
            const auto wake = start + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(k * dt));
            if (!o.free_run) {
                std::this_thread::sleep_until(wake);
                worst_lateness = std::max(worst_lateness, std::chrono::duration<double>(clock::now() - wake).count());
            }
            const auto begin = clock::now();
            const double t = k * dt;
            figure.sample(t, x_d.data(), xdot_d.data(), xddot_d.data());
            // sense: the hand's position error at this instant
            kinematics.frame_placement(hand, plant.q, placement);
            const double e[3] = {x_d[0] - placement[3], x_d[1] - placement[7], x_d[2] - placement[11]};
            const double error = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            if (t >= o.period) {
                sum_sq += error * error;
                max_error = std::max(max_error, error);
                ++measured;
            }
            // control
            const auto before_step = clock::now();
            const TaskspaceStatus status = controller.try_step({plant.q, plant.v, x_d, xdot_d, xddot_d, dt}, tau);
            const double step_time = std::chrono::duration<double>(clock::now() - before_step).count();
            if (status != TASKSPACE_STATUS_OK) {
                std::fprintf(stderr, "step %ld (t = %.3f s): %s\n", k, t, taskspace_last_error());
                return 1;
            }
            worst_step = std::max(worst_step, step_time);
            total_step += step_time;
            // actuate and integrate
            plant.advance(tau, dt, o.substeps);
            worst_iteration = std::max(worst_iteration, std::chrono::duration<double>(clock::now() - begin).count());
        }
        const double rms = std::sqrt(sum_sq / std::max(measured, 1L));
        std::printf("law %s on %s (%s), figure-8 %.0f s per cycle, %ld steps at %.0f Hz%s\n", controller.law().c_str(),
                    o.urdf.c_str(), o.frame.c_str(), o.period, steps, o.rate, o.free_run ? " (free-running)" : " (real time)");
        std::printf("RMS error %.3f mm, max %.3f mm over %d measured cycle(s)\n", rms * 1e3, max_error * 1e3, o.cycles);
        std::printf("controller step: mean %.2f us, worst %.2f us; loop iteration (sense, step, %d RK4 plant steps) worst %.2f us",
                    total_step / steps * 1e6, worst_step * 1e6, o.substeps, worst_iteration * 1e6);
        if (!o.free_run) std::printf("; worst wake-up lateness %.2f us", worst_lateness * 1e6);
        std::printf("\n");
        if (o.max_rms >= 0 && !(rms <= o.max_rms)) {
            std::fprintf(stderr, "RMS error %.6f m exceeds --max-rms %.6f m\n", rms, o.max_rms);
            return 1;
        }
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "figure8_loop: %s\n", e.what());
        return 1;
    }
}
