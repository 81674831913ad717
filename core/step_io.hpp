// core/step_io.hpp - cd_input and cd_output that own their joint arrays, for
// C++ callers (tools, tests, the simulator's drivers): copyable values, sized
// for a model at construction (not real-time), passed to cd_step as they are
// (they are a cd_input / cd_output).
#ifndef CONTACTD_CORE_STEP_IO_HPP
#define CONTACTD_CORE_STEP_IO_HPP

#include <vector>

#include "core/contactd_core.h"

namespace cd {

struct StepInput : cd_input {
    explicit StepInput(int n = 0) : cd_input(), store_(3 * (size_t)(n > 0 ? n : 0), 0.0) { bind(); }
    explicit StepInput(const cd_model *m) : StepInput(cd_model_joint_count(m))
    {
        dt = 1.0 / cd_model_rate_hz(m);
    }
    StepInput(const StepInput &o) : cd_input(o), store_(o.store_) { bind(); }
    StepInput &operator=(const StepInput &o)
    {
        cd_input::operator=(o);
        store_ = o.store_;
        bind();
        return *this;
    }
    int joints() const { return (int)(store_.size() / 3); }

private:
    std::vector<double> store_;
    void bind()
    {
        const size_t n = store_.size() / 3;
        q = store_.data();
        qd = q + n;
        tau = qd + n;
    }
};

struct StepOutput : cd_output {
    explicit StepOutput(int n = 0) : cd_output(), store_(2 * (size_t)(n > 0 ? n : 0), 0.0) { bind(); }
    explicit StepOutput(const cd_model *m) : StepOutput(cd_model_joint_count(m)) {}
    StepOutput(const StepOutput &o) : cd_output(o), store_(o.store_) { bind(); }
    StepOutput &operator=(const StepOutput &o)
    {
        cd_output::operator=(o);
        store_ = o.store_;
        bind();
        return *this;
    }
    int joints() const { return (int)(store_.size() / 2); }

private:
    std::vector<double> store_;
    void bind()
    {
        const size_t n = store_.size() / 2;
        r_joint = store_.data();
        r_joint_detect = r_joint + n;
    }
};

} // namespace cd

#endif
