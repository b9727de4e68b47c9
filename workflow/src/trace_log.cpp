#include "trace_log.hpp"

namespace pneuforce::workflow {

namespace {
std::string number_text(double v) { return db::format_number(v); }
}  // namespace

db::RigLog trace_to_rig_log(const sim::Trace& tr, const plant::Params& truth, double period_s,
                            const std::string& rig_name, bool with_internals, bool with_reference) {
  db::RigLog log;
  log.set_meta("rig", rig_name);
  log.set_meta("payload_kg", number_text(truth[plant::ParamId::payload_kg]));
  log.set_meta("supply_pa", number_text(truth[plant::ParamId::supply_pa]));
  log.set_meta("sample_period_s", number_text(period_s));
  log.set_meta("stroke_m", number_text(truth[plant::ParamId::stroke_m]));
  log.set_meta("bore_m", number_text(truth[plant::ParamId::bore_m]));
  log.set_meta("rod_m", number_text(truth[plant::ParamId::rod_m]));
  auto add = [&](const char* name, const std::vector<double>& values) { log.add_column(name) = values; };
  add("t", tr.t);
  add("u1", tr.u1);
  add("u2", tr.u2);
  add("p1", tr.p1);
  add("p2", tr.p2);
  add("x", tr.x);
  add("f", tr.f);
  if (with_reference) add("f_ref", tr.f_ref);
  add("x_true", tr.x_true);
  add("v_true", tr.v_true);
  add("p1_true", tr.p1_true);
  add("p2_true", tr.p2_true);
  add("f_true", tr.f_true);
  if (with_internals) {
    add("f_filt", tr.f_filt);
    add("df", tr.df);
    add("idf", tr.idf);
    add("s", tr.s);
    add("c1", tr.c1);
    add("alpha1_1", tr.alpha1_1);
    add("alpha2_1", tr.alpha2_1);
    add("lambda_1", tr.lambda_1);
    add("alpha1_2", tr.alpha1_2);
    add("alpha2_2", tr.alpha2_2);
    add("lambda_2", tr.lambda_2);
  }
  return log;
}

}  // namespace pneuforce::workflow
