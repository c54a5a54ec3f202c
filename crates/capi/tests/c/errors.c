/* The C API from C: every misuse gives a status code and a message naming the argument, never a crash; and a
 * valid controller steps to finite torques. Built and run by ctest (crates/capi/CMakeLists.txt with
 * TASKSPACE_BUILD_TESTS, as scripts/test-cpp.sh configures it), with the model directory as its only
 * argument. Exit status 0 when every check passes; prints "N passed, N failed". */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "taskspace.h"

static int passed = 0, failed = 0;

/* Checks that `status` is `expected` and that the thread's message contains `needle`. */
static void expect(const char *what, TaskspaceStatus status, TaskspaceStatus expected, const char *needle) {
    const char *message = taskspace_last_error();
    if (status == expected && (needle == NULL || strstr(message, needle) != NULL)) {
        passed++;
    } else {
        failed++;
        fprintf(stderr, "FAIL %s: status %d (expected %d), message '%s' (expected to contain '%s')\n", what, (int)status,
                (int)expected, message, needle ? needle : "");
    }
}

static void check(const char *what, int ok) {
    if (ok) {
        passed++;
    } else {
        failed++;
        fprintf(stderr, "FAIL %s\n", what);
    }
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s MODELS_DIR\n", argv[0]);
        return 2;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/sarcos_master_arm.urdf", argv[1]);

    /* models: NULL arguments, a missing file, bad URDF text, then a good one */
    TaskspaceModel *model = NULL;
    expect("NULL path", taskspace_model_from_urdf_file(NULL, &model), TASKSPACE_STATUS_NULL_POINTER, "path is NULL");
    expect("NULL out", taskspace_model_from_urdf_file(path, NULL), TASKSPACE_STATUS_NULL_POINTER, "out is NULL");
    expect("missing file", taskspace_model_from_urdf_file("/no/such/arm.urdf", &model), TASKSPACE_STATUS_MODEL,
           "/no/such/arm.urdf");
    expect("not XML", taskspace_model_from_urdf_string("<robot name='x'><link", &model), TASKSPACE_STATUS_MODEL,
           "malformed URDF");
    expect("missing link",
           taskspace_model_from_urdf_string("<robot name='r'><link name='a'/><joint name='j' type='fixed'>"
                                            "<parent link='a'/><child link='b'/></joint></robot>",
                                            &model),
           TASKSPACE_STATUS_MODEL, "'b'");
    check("no model after failures", model == NULL);
    expect("good file", taskspace_model_from_urdf_file(path, &model), TASKSPACE_STATUS_OK, NULL);
    if (model == NULL) {
        fprintf(stderr, "cannot continue without the model\n");
        return 1;
    }
    size_t nv = 0, frame = 0;
    expect("nv", taskspace_model_nv(model, &nv), TASKSPACE_STATUS_OK, NULL);
    check("nv is 7", nv == 7);
    expect("NULL model", taskspace_model_nv(NULL, &nv), TASKSPACE_STATUS_NULL_POINTER, "model is NULL");
    expect("unknown frame", taskspace_model_frame_index(model, "hnad", &frame), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "hnad");
    expect("frame index", taskspace_model_frame_index(model, "hand", &frame), TASKSPACE_STATUS_OK, NULL);
    const char *name = NULL;
    expect("joint name out of range", taskspace_model_joint_name(model, 7, &name), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "7 joints");

    /* dynamics: lengths, NaN, NULL buffers, constants out of range */
    TaskspaceDynamics *dyn = NULL;
    expect("dynamics", taskspace_dynamics_new(model, &dyn), TASKSPACE_STATUS_OK, NULL);
    double q[7] = {0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0}, v[7] = {0}, a[7] = {0}, tau[7], mass[49], jac[42];
    expect("rnea", taskspace_rnea(dyn, q, 7, v, 7, a, 7, tau, 7), TASKSPACE_STATUS_OK, NULL);
    double g[7];
    expect("gravity", taskspace_gravity(dyn, q, 7, g, 7), TASKSPACE_STATUS_OK, NULL);
    int same = 1;
    for (int i = 0; i < 7; i++) same = same && fabs(g[i] - tau[i]) < 1e-12;
    check("rnea at rest is gravity", same);
    expect("short q", taskspace_rnea(dyn, q, 6, v, 7, a, 7, tau, 7), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "q has 6 elements, expected 7");
    expect("short out", taskspace_rnea(dyn, q, 7, v, 7, a, 7, tau, 3), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "out has 3 elements, expected 7");
    expect("NULL v", taskspace_rnea(dyn, q, 7, NULL, 7, a, 7, tau, 7), TASKSPACE_STATUS_NULL_POINTER, "v is NULL");
    v[3] = NAN;
    expect("NaN v", taskspace_rnea(dyn, q, 7, v, 7, a, 7, tau, 7), TASKSPACE_STATUS_NON_FINITE, "v[3]");
    v[3] = 0.0;
    expect("crba size", taskspace_crba(dyn, q, 7, mass, 48), TASKSPACE_STATUS_DIMENSION_MISMATCH, "expected 49");
    expect("crba", taskspace_crba(dyn, q, 7, mass, 49), TASKSPACE_STATUS_OK, NULL);
    check("M symmetric, positive diagonal", mass[1] == mass[7] && mass[0] > 0.0);
    expect("bad reference", taskspace_frame_jacobian(dyn, frame, 7, q, 7, jac, 42), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "reference = 7");
    expect("bad frame", taskspace_frame_jacobian(dyn, 999, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q, 7, jac, 42),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "frame = 999");
    expect("jacobian", taskspace_frame_jacobian(dyn, frame, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q, 7, jac, 42),
           TASKSPACE_STATUS_OK, NULL);
    double placement[16];
    expect("placement", taskspace_frame_placement(dyn, frame, q, 7, placement, 16), TASKSPACE_STATUS_OK, NULL);
    check("placement's last row", placement[12] == 0.0 && placement[15] == 1.0);
    expect("misaligned", taskspace_gravity(dyn, (const double *)((const char *)q + 1), 7, g, 7),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "aligned");

    /* controllers: an unknown law, bad gains, bad tasks, bad step inputs */
    TaskspaceController *ctrl = NULL;
    TaskspaceTask task = {TASKSPACE_TASK_POSITION, "hand", {0.0, 0.0, 0.0}};
    expect("unknown law", taskspace_controller_new(model, "khatibb", &task, NULL, &ctrl), TASKSPACE_STATUS_UNKNOWN_LAW,
           "khatibb");
    expect("NULL law", taskspace_controller_new(model, NULL, &task, NULL, &ctrl), TASKSPACE_STATUS_NULL_POINTER,
           "law is NULL");
    expect("gains typo", taskspace_controller_new(model, "acc2", &task, "{\"kpp\": 10}", &ctrl),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "kpp");
    expect("negative gain", taskspace_controller_new(model, "acc2", &task, "{\"kd\": -1}", &ctrl),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "kd");
    expect("short gains", taskspace_controller_new(model, "acc2", &task, "{\"kqd\": [1, 2]}", &ctrl),
           TASKSPACE_STATUS_DIMENSION_MISMATCH, "gains.kqd has 2 elements, expected 7");
    TaskspaceTask bad_frame = {TASKSPACE_TASK_POSITION, "hnad", {0.0, 0.0, 0.0}};
    expect("unknown task frame", taskspace_controller_new(model, "acc2", &bad_frame, NULL, &ctrl),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "hnad");
    TaskspaceTask bad_kind = {5, "hand", {0.0, 0.0, 0.0}};
    expect("task kind", taskspace_controller_new(model, "acc2", &bad_kind, NULL, &ctrl),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "task.kind = 5");
    check("no controller after failures", ctrl == NULL);
    expect("controller", taskspace_controller_new(model, "acc2", &task, "{\"kp\": 120}", &ctrl), TASKSPACE_STATUS_OK,
           NULL);

    double x_d[3] = {0.40, 0.44, 0.02}, zero3[3] = {0.0, 0.0, 0.0}, qdot[7] = {0};
    TaskspaceStepInput in = {q, 7, qdot, 7, x_d, 3, zero3, 3, zero3, 3, 0.002, NULL, 0, NULL, 0};
    expect("step", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_OK, NULL);
    int finite = 1;
    for (int i = 0; i < 7; i++) finite = finite && isfinite(tau[i]);
    check("finite torque", finite);
    double last_good[7];
    memcpy(last_good, tau, sizeof last_good);
    expect("short tau", taskspace_controller_step(ctrl, &in, tau, 6), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "tau has 6 elements, expected 7");
    check("tau untouched after an error", memcmp(tau, last_good, sizeof last_good) == 0);
    in.x_d_len = 7;
    expect("x_d length", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "taskspace_controller_step: input.x_d has 7 elements, expected 3");
    in.x_d_len = 3;
    qdot[2] = NAN;
    expect("NaN qdot", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_NON_FINITE,
           "input.qdot[2] is not finite");
    check("tau untouched after a NaN input", memcmp(tau, last_good, sizeof last_good) == 0);
    qdot[2] = 0.0;
    in.dt = 0.0;
    expect("zero dt", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_INVALID_ARGUMENT, "dt");
    in.dt = 0.002;
    in.feedback_x = x_d;
    in.feedback_x_len = 3;
    expect("half feedback", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_NULL_POINTER,
           "feedback_xdot is NULL");
    in.feedback_xdot = zero3;
    in.feedback_xdot_len = 3;
    in.feedback_x_len = 2;
    expect("feedback_x length", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "input.feedback_x has 2 elements, expected 3");
    in.feedback_x = NULL;
    in.feedback_xdot = NULL;
    expect("NULL input", taskspace_controller_step(ctrl, NULL, tau, 7), TASKSPACE_STATUS_NULL_POINTER, "input is NULL");
    expect("NULL controller", taskspace_controller_step(NULL, &in, tau, 7), TASKSPACE_STATUS_NULL_POINTER,
           "controller is NULL");
    expect("step again", taskspace_controller_step(ctrl, &in, tau, 7), TASKSPACE_STATUS_OK, NULL);

    /* a step with the caller's terms: the model's own M, bias, x, J and J̇q̇ give the model's torque */
    double bias[7], jac_rows[42], accel[6], x[3], own_tau[7], terms_tau[7];
    expect("crba for terms", taskspace_crba(dyn, q, 7, mass, 49), TASKSPACE_STATUS_OK, NULL);
    expect("bias for terms", taskspace_bias_forces(dyn, q, 7, qdot, 7, bias, 7), TASKSPACE_STATUS_OK, NULL);
    expect("jacobian for terms", taskspace_frame_jacobian(dyn, frame, TASKSPACE_JACOBIAN_WORLD_ALIGNED, q, 7, jac_rows, 42),
           TASKSPACE_STATUS_OK, NULL);
    expect("bias acceleration", taskspace_frame_bias_acceleration(dyn, frame, q, 7, qdot, 7, accel, 6), TASKSPACE_STATUS_OK,
           NULL);
    expect("placement for terms", taskspace_frame_placement(dyn, frame, q, 7, placement, 16), TASKSPACE_STATUS_OK, NULL);
    x[0] = placement[3], x[1] = placement[7], x[2] = placement[11];
    /* rows 0..3 of the 6 x 7 row-major Jacobian are the position task's J; accel[0..3] its J̇q̇ */
    TaskspaceDynamicsTerms terms = {mass, 49, bias, 7, x, 3, jac_rows, 21, accel, 3, NULL, 0};
    expect("reset", taskspace_controller_reset(ctrl), TASKSPACE_STATUS_OK, NULL);
    expect("own step", taskspace_controller_step(ctrl, &in, own_tau, 7), TASKSPACE_STATUS_OK, NULL);
    expect("reset", taskspace_controller_reset(ctrl), TASKSPACE_STATUS_OK, NULL);
    expect("terms step", taskspace_controller_step_with_terms(ctrl, &in, &terms, terms_tau, 7), TASKSPACE_STATUS_OK, NULL);
    same = 1;
    for (int i = 0; i < 7; i++) same = same && fabs(own_tau[i] - terms_tau[i]) <= 1e-9 * (1.0 + fabs(own_tau[i]));
    check("the model's terms give the model's torque", same);
    memcpy(last_good, terms_tau, sizeof last_good);
    expect("NULL terms", taskspace_controller_step_with_terms(ctrl, &in, NULL, terms_tau, 7), TASKSPACE_STATUS_NULL_POINTER,
           "terms is NULL");
    terms.jacobian_len = 42;
    expect("terms.jacobian length", taskspace_controller_step_with_terms(ctrl, &in, &terms, terms_tau, 7),
           TASKSPACE_STATUS_DIMENSION_MISMATCH, "taskspace_controller_step_with_terms: terms.jacobian has 42 elements, expected 21");
    terms.jacobian_len = 21;
    bias[5] = NAN;
    expect("NaN terms.bias", taskspace_controller_step_with_terms(ctrl, &in, &terms, terms_tau, 7), TASKSPACE_STATUS_NON_FINITE,
           "terms.bias[5]");
    check("tau untouched after bad terms", memcmp(terms_tau, last_good, sizeof last_good) == 0);
    TaskspaceController *vel_int = NULL;
    expect("law 1", taskspace_controller_new(model, "vel-int", &task, NULL, &vel_int), TASKSPACE_STATUS_OK, NULL);
    bias[5] = 0.0;
    expect("law 1 refuses terms", taskspace_controller_step_with_terms(vel_int, &in, &terms, terms_tau, 7),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "q_r");
    taskspace_controller_free(vel_int);

    /* rotor inertia: a new model, its M with the armature on the diagonal */
    double armature[7] = {0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02}, geared_mass[49];
    TaskspaceModel *geared = NULL;
    TaskspaceDynamics *geared_dyn = NULL;
    armature[2] = -1.0;
    expect("negative armature", taskspace_model_with_armature(model, armature, 7, &geared), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "armature -1");
    armature[2] = 0.2;
    expect("armature length", taskspace_model_with_armature(model, armature, 6, &geared),
           TASKSPACE_STATUS_DIMENSION_MISMATCH, "armature has 6 elements, expected 7");
    check("no model after failures", geared == NULL);
    expect("with armature", taskspace_model_with_armature(model, armature, 7, &geared), TASKSPACE_STATUS_OK, NULL);
    expect("geared dynamics", taskspace_dynamics_new(geared, &geared_dyn), TASKSPACE_STATUS_OK, NULL);
    expect("geared crba", taskspace_crba(geared_dyn, q, 7, geared_mass, 49), TASKSPACE_STATUS_OK, NULL);
    same = 1;
    for (int r = 0; r < 7; r++)
        for (int c = 0; c < 7; c++) same = same && geared_mass[7 * r + c] == mass[7 * r + c] + (r == c ? armature[r] : 0.0);
    check("armature on M's diagonal", same);
    taskspace_dynamics_free(geared_dyn);
    taskspace_model_free(geared);

    /* retuning in place: gains struct, JSON, task */
    TaskspaceGains gains;
    expect("gains default", taskspace_gains_default(&gains), TASKSPACE_STATUS_OK, NULL);
    gains.n = 6;
    expect("gains.n", taskspace_controller_set_gains(ctrl, &gains), TASKSPACE_STATUS_DIMENSION_MISMATCH, "gains.n = 6");
    gains.n = 7;
    gains.kqd = NULL;
    expect("NULL gains.kqd", taskspace_controller_set_gains(ctrl, &gains), TASKSPACE_STATUS_NULL_POINTER,
           "gains.kqd is NULL");
    taskspace_gains_default(&gains);
    gains.hsu_pinv_rate = 9;
    expect("pinv rate", taskspace_controller_set_gains(ctrl, &gains), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "hsu_pinv_rate = 9");
    gains.hsu_pinv_rate = TASKSPACE_PINV_RATE_ANALYTIC;
    gains.kp = NAN;
    expect("NaN kp", taskspace_controller_set_gains(ctrl, &gains), TASKSPACE_STATUS_INVALID_ARGUMENT, "kp");
    /* gains derived for the arm in the caller's storage */
    double storage[35], rest[7] = {0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0};
    TaskspaceGains derived;
    expect("gains for robot", taskspace_gains_for_robot(model, rest, 7, storage, 35, &derived), TASKSPACE_STATUS_OK, NULL);
    check("derived gains in the storage", derived.n == 7 && derived.kqd == storage && derived.q_rest[3] == 1.57);
    expect("short storage", taskspace_gains_for_robot(model, rest, 7, storage, 30, &derived),
           TASKSPACE_STATUS_DIMENSION_MISMATCH, "storage_len = 30");
    expect("gains for robot, NULL model", taskspace_gains_for_robot(NULL, rest, 7, storage, 35, &derived),
           TASKSPACE_STATUS_NULL_POINTER, "model is NULL");
    TaskspaceGains current;
    expect("gains", taskspace_controller_gains(ctrl, &current), TASKSPACE_STATUS_OK, NULL);
    check("rejected gains left the old ones", current.kp == 120.0);
    gains.kp = 150.0;
    expect("set gains", taskspace_controller_set_gains(ctrl, &gains), TASKSPACE_STATUS_OK, NULL);
    check("gains read back", current.kp == 120.0 && taskspace_controller_gains(ctrl, &current) == 0 && current.kp == 150.0);
    expect("set gains json", taskspace_controller_set_gains_json(ctrl, "{\"alpha\": -2}"),
           TASKSPACE_STATUS_INVALID_ARGUMENT, "alpha");
    TaskspaceTask pose = {TASKSPACE_TASK_POSE, "hand", {0.0, 0.0, 0.0}};
    expect("task kind change", taskspace_controller_set_task(ctrl, &pose), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "build a new controller");
    TaskspaceTask tool = {TASKSPACE_TASK_POSITION, "hand", {0.0, 0.0, 0.05}};
    expect("set task", taskspace_controller_set_task(ctrl, &tool), TASKSPACE_STATUS_OK, NULL);
    expect("reset_to short", taskspace_controller_reset_to(ctrl, q, 2), TASKSPACE_STATUS_DIMENSION_MISMATCH,
           "q has 2 elements");
    expect("reset_to", taskspace_controller_reset_to(ctrl, q, 7), TASKSPACE_STATUS_OK, NULL);
    double q_r[7];
    expect("no q_r for acc2", taskspace_controller_reference_posture(ctrl, q_r, 7), TASKSPACE_STATUS_INVALID_ARGUMENT,
           "acc2 keeps no reference posture");
    TaskspaceDimensions dims;
    expect("dimensions", taskspace_controller_dimensions(ctrl, &dims), TASKSPACE_STATUS_OK, NULL);
    check("dimensions", dims.nv == 7 && dims.task_dim == 3 && dims.task_coordinates == 3);

    /* every law by name, each steps to a finite torque */
    for (size_t k = 0; k < 8; k++) {
        const char *law = NULL;
        TaskspaceController *c = NULL;
        expect("law name", taskspace_law_name(k, &law), TASKSPACE_STATUS_OK, NULL);
        expect("build law", taskspace_controller_new(model, law, &task, NULL, &c), TASKSPACE_STATUS_OK, NULL);
        expect("step law", taskspace_controller_step(c, &in, tau, 7), TASKSPACE_STATUS_OK, NULL);
        int ok = 1;
        for (int i = 0; i < 7; i++) ok = ok && isfinite(tau[i]);
        check(law ? law : "law", ok);
        taskspace_controller_free(c);
    }
    expect("law index", taskspace_law_name(8, &name), TASKSPACE_STATUS_INVALID_ARGUMENT, "0 to 7");

    taskspace_controller_free(ctrl);
    taskspace_dynamics_free(dyn);
    taskspace_model_free(model);
    taskspace_model_free(NULL);
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
