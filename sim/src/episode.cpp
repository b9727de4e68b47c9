#include "pneuforce/sim/episode.hpp"

#include <cmath>
#include <fstream>

#include "pneuforce/core/error.hpp"

namespace pneuforce::sim {

using plant::ParamId;

void Trace::reserve(std::size_t n) {
  for (auto* v : {&t, &u1, &u2, &p1, &p2, &x, &f, &f_ref, &x_true, &v_true, &p1_true, &p2_true,
                  &f_true, &f_filt, &df, &idf, &s, &c1, &alpha1_1, &alpha2_1, &lambda_1,
                  &alpha1_2, &alpha2_2, &lambda_2})
    v->reserve(n);
}

namespace {
bool state_ok(const plant::SimulatedRig& rig, double margin, std::string* why) {
  const auto& st = rig.true_state();
  if (!(std::isfinite(st.x) && std::isfinite(st.v) && std::isfinite(st.p1) && std::isfinite(st.p2))) {
    *why = "simulation went non-finite at t = " + std::to_string(rig.time_s()) + " s";
    return false;
  }
  const double stroke = rig.model().p[ParamId::stroke_m];
  if (st.x < -margin || st.x > stroke + margin) {
    *why = "piston hit an end stop at t = " + std::to_string(rig.time_s()) + " s";
    return false;
  }
  return true;
}

// True states are those at the start of the period, when the sensors were read.
void record_sample(Trace& tr, const plant::State<double>& st, double f_true, const plant::RigSample& m,
                   double u1, double u2, double f_ref, const controller::Internals* in) {
  tr.t.push_back(m.t);
  tr.u1.push_back(u1);
  tr.u2.push_back(u2);
  tr.p1.push_back(m.p1);
  tr.p2.push_back(m.p2);
  tr.x.push_back(m.x);
  tr.f.push_back(m.f);
  tr.f_ref.push_back(f_ref);
  tr.x_true.push_back(st.x);
  tr.v_true.push_back(st.v);
  tr.p1_true.push_back(st.p1);
  tr.p2_true.push_back(st.p2);
  tr.f_true.push_back(f_true);
  if (in) {
    tr.f_filt.push_back(in->f_filt);
    tr.df.push_back(in->df);
    tr.idf.push_back(in->idf);
    tr.s.push_back(in->s);
    tr.c1.push_back(in->c1);
    tr.alpha1_1.push_back(in->alpha1[0]);
    tr.alpha2_1.push_back(in->alpha2[0]);
    tr.lambda_1.push_back(in->lambda[0]);
    tr.alpha1_2.push_back(in->alpha1[1]);
    tr.alpha2_2.push_back(in->alpha2[1]);
    tr.lambda_2.push_back(in->lambda[1]);
  }
}
}  // namespace

EpisodeResult run_closed_loop(const plant::Params& truth, controller::Controller& controller,
                              const Scenario& scenario, const EpisodeOptions& options,
                              double f0_n) {
  plant::Params p = truth;
  p[ParamId::payload_kg] = scenario.payload_kg;
  plant::SimulatedRigOptions rig_options = options.rig;
  rig_options.period_s = controller.period_s();
  plant::SimulatedRig rig(p, rig_options);
  rig.reset_to_contact(f0_n >= 0.0 ? f0_n : scenario.f0_n);

  EpisodeResult result;
  const double period = rig_options.period_s;
  const long long periods = static_cast<long long>(std::llround(scenario.duration_s / period));
  if (options.record) result.trace.reserve(static_cast<std::size_t>(periods));
  MetricsAccumulator metrics(period);

  auto sample = [&rig, exact = options.exact_sensors] {
    if (!exact) return rig.read();
    const plant::State<double>& st = rig.true_state();
    return plant::RigSample{rig.time_s(), st.p1, st.p2, st.x, rig.true_contact_force()};
  };
  plant::RigSample m = sample();
  controller::Reference ref = scenario.at(0.0);
  controller.reset(controller::Measurement{m.t, m.f, m.p1, m.p2, m.x}, ref);
  for (long long k = 0; k < periods; ++k) {
    if (k > 0) {
      m = sample();
      ref = scenario.at(m.t);
    }
    const controller::Command cmd = controller.step(controller::Measurement{m.t, m.f, m.p1, m.p2, m.x}, ref);
    double u1 = 0.0, u2 = 0.0;
    const double f_true = rig.true_contact_force();
    const plant::State<double> start = rig.true_state();
    // The log's row k holds the commands applied during period k, as the D/A produced them.
    rig.write_and_advance(cmd.u1, cmd.u2, &u1, &u2);
    if (options.record) record_sample(result.trace, start, f_true, m, u1, u2, ref.f, &controller.internals());
    metrics.add(m.t, ref.f, f_true, u1, u2);
    if (!state_ok(rig, options.end_stop_margin_m, &result.failure)) {
      result.ok = false;
      break;
    }
  }
  result.metrics = metrics.finish(rig.air_used_kg());
  result.simulated_s = rig.time_s();
  return result;
}

EpisodeResult run_open_loop(const plant::Params& truth, const OpenLoopInput& input,
                            const EpisodeOptions& options, double f0_n) {
  plant::SimulatedRig rig(truth, options.rig);
  rig.reset_to_contact(f0_n);
  EpisodeResult result;
  const double period = options.rig.period_s;
  const double end = input.t.empty() ? 0.0 : input.t.back() + period;
  const long long periods = static_cast<long long>(std::llround(end / period));
  if (options.record) result.trace.reserve(static_cast<std::size_t>(periods));
  MetricsAccumulator metrics(period);
  std::size_t row = 0;
  for (long long k = 0; k < periods; ++k) {
    const plant::RigSample m = rig.read();
    while (row + 1 < input.t.size() && input.t[row + 1] <= m.t + 1e-9) ++row;
    const double f_true = rig.true_contact_force();
    const plant::State<double> start = rig.true_state();
    double u1 = 0.0, u2 = 0.0;
    rig.write_and_advance(input.u1[row], input.u2[row], &u1, &u2);
    if (options.record) record_sample(result.trace, start, f_true, m, u1, u2, std::nan(""), nullptr);
    metrics.add(m.t, f_true, f_true, u1, u2);
    if (!state_ok(rig, options.end_stop_margin_m, &result.failure)) {
      result.ok = false;
      break;
    }
  }
  result.metrics = metrics.finish(rig.air_used_kg());
  result.simulated_s = rig.time_s();
  return result;
}

OpenLoopInput open_loop_input_from_csv(const std::string& path) {
  // Reuse the reference reader's strictness: a t,u1,u2 file is read as two tables.
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open input file");
  OpenLoopInput out;
  std::string line;
  int line_no = 0;
  int cols[3] = {-1, -1, -1};
  std::size_t columns = 0;
  const char* names[3] = {"t", "u1", "u2"};
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::size_t start = 0;
    while (true) {
      const auto comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (columns == 0) {
      columns = fields.size();
      for (std::size_t i = 0; i < fields.size(); ++i)
        for (int c = 0; c < 3; ++c)
          if (fields[i] == names[c]) cols[c] = static_cast<int>(i);
      for (int c = 0; c < 3; ++c)
        if (cols[c] < 0)
          throw InputError(located(path, line_no, 1, std::string("expected a header row with column '") + names[c] + "'"));
      continue;
    }
    if (fields.size() != columns)
      throw InputError(located(path, line_no, 1, "expected " + std::to_string(columns) + " fields, got " + std::to_string(fields.size())));
    double values[3];
    for (int c = 0; c < 3; ++c) {
      const std::string& text = fields[static_cast<std::size_t>(cols[c])];
      int column = 1;
      for (int i = 0; i < cols[c]; ++i) column += static_cast<int>(fields[static_cast<std::size_t>(i)].size()) + 1;
      char* end = nullptr;
      values[c] = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(values[c]))
        throw InputError(located(path, line_no, column, std::string("column '") + names[c] + "': expected a finite number"));
      if (c > 0 && std::abs(values[c]) > 1.05)
        throw InputError(located(path, line_no, column, std::string("column '") + names[c] + "': command outside [-1.05, 1.05]"));
      if (c == 0 && !out.t.empty() && !(values[0] > out.t.back()))
        throw InputError(located(path, line_no, column, "column 't': time must strictly increase"));
    }
    out.t.push_back(values[0]);
    out.u1.push_back(values[1]);
    out.u2.push_back(values[2]);
  }
  if (out.t.empty()) throw InputError(path + ": expected at least one row of commands");
  return out;
}

}  // namespace pneuforce::sim
