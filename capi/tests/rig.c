/* A rig loop in C against flexlink's plant: y = measure, u = step(t, y), apply u.
 * Prints "t,u" per sample (%.17g, round-trip exact); exits non-zero on any failure,
 * after checking that bad arguments are refused with a status. Usage: rig SCENARIO.toml */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flexlink.h"

static char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = malloc((size_t)n);
    if (!text || fread(text, 1, (size_t)n, f) != (size_t)n) { fclose(f); free(text); return NULL; }
    fclose(f);
    *len = (size_t)n;
    return text;
}

#define CHECK(cond, ...) do { if (!(cond)) { fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); return 1; } } while (0)

int main(int argc, char **argv) {
    CHECK(argc == 2, "usage: rig SCENARIO.toml");
    size_t len = 0;
    char *toml = read_file(argv[1], &len);
    CHECK(toml, "cannot read %s", argv[1]);
    char err[512];
    FlexlinkController *ctrl = flexlink_controller_new(toml, len, err, sizeof err);
    CHECK(ctrl, "controller: %s", err);
    FlexlinkPlant *plant = flexlink_plant_new(toml, len, err, sizeof err);
    CHECK(plant, "plant: %s", err);
    free(toml);

    /* Bad input is a status with a reason, never a crash. */
    CHECK(!flexlink_controller_new(NULL, 0, err, sizeof err) && strstr(err, "null"), "null toml: %s", err);
    CHECK(!flexlink_controller_new("[plant]\npreset = 1", 19, err, sizeof err) && strstr(err, "preset"),
          "bad toml: %s", err);
    size_t ny = flexlink_controller_measurement_len(ctrl);
    CHECK(ny == flexlink_plant_measurement_len(plant) && ny > 0 && ny <= 12, "ny = %zu", ny);
    double y[12] = {0}, u = 0.0;
    CHECK(flexlink_controller_step(NULL, 0.0, y, ny, &u) == FLEXLINK_ERR_NULL, "null ctrl");
    CHECK(flexlink_controller_step(ctrl, 0.0, NULL, ny, &u) == FLEXLINK_ERR_NULL, "null y");
    CHECK(flexlink_controller_step(ctrl, 0.0, y, ny, NULL) == FLEXLINK_ERR_NULL, "null u");
    CHECK(flexlink_controller_step(ctrl, 0.0, y, ny + 1, &u) == FLEXLINK_ERR_LENGTH, "wrong ny");
    CHECK(strstr(flexlink_controller_last_error(ctrl), "expected"), "reason: %s",
          flexlink_controller_last_error(ctrl));
    CHECK(flexlink_plant_measure(plant, y, ny + 1) == FLEXLINK_ERR_LENGTH, "plant ny");
    CHECK(flexlink_controller_measurement_name(ctrl, ny) == NULL, "name out of range");
    CHECK(flexlink_controller_input_unit(ctrl) != NULL, "unit");

    /* The loop: flexlink run's, sample by sample. */
    double dt = flexlink_plant_step_s(plant);
    size_t steps = flexlink_plant_n_steps(plant);
    for (size_t k = 0; k <= steps; k++) {
        double t = (double)k * dt;
        CHECK(flexlink_plant_measure(plant, y, ny) == FLEXLINK_OK, "measure: %s", flexlink_plant_last_error(plant));
        CHECK(flexlink_controller_step(ctrl, t, y, ny, &u) == FLEXLINK_OK, "step: %s",
              flexlink_controller_last_error(ctrl));
        printf("%.17g,%.17g\n", t, u);
        if (k < steps)
            CHECK(flexlink_plant_step(plant, u) == FLEXLINK_OK, "plant: %s", flexlink_plant_last_error(plant));
    }
    flexlink_controller_free(ctrl);
    flexlink_plant_free(plant);
    flexlink_controller_free(NULL);
    return 0;
}
