// pipe_isph from C++: a small RAII wrapper over the C API (include/pipe_isph.h), which turns
// statuses into exceptions. Run by `cargo xtask test`; exits nonzero on failure.
//
//   c++ -std=c++17 -Iinclude examples/cpp/simulate.cpp -Ltarget/release -lpipe_isph -Wl,-rpath,target/release
#include "pipe_isph.h"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pipe_isph {

struct Failure : std::runtime_error {
    PipeIsphStatus status;
    Failure(PipeIsphStatus s, const std::string &m) : std::runtime_error(m), status(s) {}
};

class Config {
  public:
    Config() : c_(pipe_isph_config_new(), pipe_isph_config_free) {
        if (!c_) throw std::bad_alloc();
    }
    Config &set(const char *name, double value) {
        PipeIsphStatus s = pipe_isph_config_set(c_.get(), name, value);
        if (s != PIPE_ISPH_STATUS_OK) throw Failure(s, pipe_isph_config_last_error(c_.get()));
        return *this;
    }
    PipeIsphConfig *raw() const { return c_.get(); }

  private:
    std::unique_ptr<PipeIsphConfig, void (*)(PipeIsphConfig *)> c_;
};

class Simulation {
  public:
    explicit Simulation(const Config &config) : s_(pipe_isph_new(config.raw()), pipe_isph_free) {
        if (!s_) throw Failure(PIPE_ISPH_STATUS_INVALID_CONFIG, pipe_isph_config_last_error(config.raw()));
    }
    void advance_to(double t) { check(pipe_isph_advance_to(s_.get(), t)); }
    void set_valve_opening(double v) { check(pipe_isph_set_valve_opening(s_.get(), v)); }
    PipeIsphOutputs outputs() const {
        PipeIsphOutputs o{};
        check(pipe_isph_outputs(s_.get(), &o));
        return o;
    }
    std::vector<unsigned char> save() const {
        size_t size = 0;
        check(pipe_isph_save_state(s_.get(), nullptr, 0, &size));
        std::vector<unsigned char> bytes(size);
        check(pipe_isph_save_state(s_.get(), bytes.data(), bytes.size(), &size));
        return bytes;
    }
    void restore(const std::vector<unsigned char> &bytes) {
        check(pipe_isph_restore_state(s_.get(), bytes.data(), bytes.size()));
    }

  private:
    void check(PipeIsphStatus s) const {
        if (s != PIPE_ISPH_STATUS_OK) throw Failure(s, pipe_isph_last_error(s_.get()));
    }
    std::unique_ptr<PipeIsph, void (*)(PipeIsph *)> s_;
};

}  // namespace pipe_isph

int main() {
    using namespace pipe_isph;
    int failures = 0;
    try {
        Config cfg;
        try {
            cfg.set("inclination", 95.0);
            std::fprintf(stderr, "inclination 95 accepted\n");
            failures++;
        } catch (const Failure &e) {
            std::printf("refused as expected: %s\n", e.what());
        }
        cfg.set("particles_per_height", 8).set("tube_length", 0.4).set("tube_height", 0.05);

        // two simulations at once are independent: interleaved they give what one gives alone
        Simulation a(cfg), b(cfg);
        b.set_valve_opening(0.5);  // a different run, interleaved with the first
        for (int k = 1; k <= 3; k++) {
            a.advance_to(0.05 * k);
            b.advance_to(0.05 * k);
        }
        Simulation alone(cfg);  // the same communication points, on its own
        for (int k = 1; k <= 3; k++) alone.advance_to(0.05 * k);
        PipeIsphOutputs oa = a.outputs(), ob = b.outputs(), o1 = alone.outputs();
        (void)ob;
        if (oa.front_position != o1.front_position || oa.outflow_rate != o1.outflow_rate || oa.steps != o1.steps) {
            std::fprintf(stderr, "instances are not independent\n");
            failures++;
        }
        std::vector<unsigned char> saved = a.save();
        a.advance_to(0.2);
        PipeIsphOutputs first = a.outputs();
        a.restore(saved);
        a.advance_to(0.2);
        PipeIsphOutputs second = a.outputs();
        if (first.front_position != second.front_position || first.time != second.time) {
            std::fprintf(stderr, "restore is not bit-identical\n");
            failures++;
        }
        std::printf("t = %.3f s  front_position = %.4f m  froude_number = %.4f  outflow_rate = %.4e m3/s\n",
                    second.time, second.front_position, second.froude_number, second.outflow_rate);
        try {
            a.restore(std::vector<unsigned char>(10, 0));
            std::fprintf(stderr, "junk state accepted\n");
            failures++;
        } catch (const Failure &e) {
            std::printf("refused as expected: %s\n", e.what());
        }
    } catch (const std::exception &e) {
        std::fprintf(stderr, "unexpected failure: %s\n", e.what());
        return 1;
    }
    if (failures) return 1;
    std::printf("simulate.cpp: all checks passed\n");
    return 0;
}
