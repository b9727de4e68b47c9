// The stand-in comedilib (fake_comedi.h): the calls the rig's Comedi backend makes, over a card
// held in this file. Conversions follow comedilib's lib/range.c: to_phys is linear over
// [min, max] in maxdata steps (NaN at a rail with COMEDI_OOR_NAN), from_phys rounds to the
// nearest code and clamps to [0, maxdata].
#include "fake_comedi.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

struct comedi_t_struct {
  int open = 0;
};

namespace {

struct Input {
  double volts = 0.0;
  unsigned dither = 0;
  bool exact = false;
  lsampl_t code = 0;
};

struct Output {
  lsampl_t code = 0, min_code = 0, max_code = 0;
  unsigned range = 0;
  bool written = false;
};

struct Subdevice {
  int type = COMEDI_SUBD_UNUSED;
  unsigned n_channels = 0;
  lsampl_t maxdata = 0;
  unsigned n_ranges = 0;
  comedi_range ranges[FAKE_COMEDI_MAX_RANGES] = {};
  Input in[FAKE_COMEDI_MAX_CHANNELS];
  Output out[FAKE_COMEDI_MAX_CHANNELS];
};

struct Failure {
  long first = -1, count = 0;
  int errnum = 0;
  bool hits(long call) const { return call >= first && call < first + count; }
};

struct Card {
  Subdevice sub[FAKE_COMEDI_MAX_SUBDEVICES];
  comedi_t_struct handle;
  int open_handles = 0;
  int open_errno = 0;
  long reads = 0, writes = 0;
  Failure fail_read, fail_write;
  fake_comedi_hook hook = nullptr;
  void* hook_user = nullptr;
  int last_errno = 0;
  comedi_oor_behavior oor = COMEDI_OOR_NAN;  // comedilib's default
};

Card g_card;

void set_ranges(Subdevice& s, std::initializer_list<comedi_range> ranges) {
  s.n_ranges = 0;
  for (const comedi_range& r : ranges) s.ranges[s.n_ranges++] = r;
}

void default_card() {
  g_card = Card{};
  Subdevice& ai = g_card.sub[0];
  ai.type = COMEDI_SUBD_AI;
  ai.n_channels = 16;
  ai.maxdata = 65535;
  set_ranges(ai, {{-10.0, 10.0, UNIT_volt}, {0.0, 10.0, UNIT_volt}, {-5.0, 5.0, UNIT_volt}});
  Subdevice& ao = g_card.sub[1];
  ao.type = COMEDI_SUBD_AO;
  ao.n_channels = 2;
  ao.maxdata = 65535;
  set_ranges(ao, {{0.0, 10.0, UNIT_volt}, {-10.0, 10.0, UNIT_volt}});
  Subdevice& dio = g_card.sub[2];
  dio.type = COMEDI_SUBD_DIO;
  dio.n_channels = 8;
  dio.maxdata = 1;
  set_ranges(dio, {{0.0, 5.0, UNIT_volt}});
}

struct Init {
  Init() { default_card(); }
} g_init;

bool valid_handle(comedi_t* it) { return it == &g_card.handle && g_card.handle.open; }

Subdevice* subdevice(comedi_t* it, unsigned s) {
  if (!valid_handle(it) || s >= FAKE_COMEDI_MAX_SUBDEVICES || g_card.sub[s].type == COMEDI_SUBD_UNUSED) {
    g_card.last_errno = EINVAL;
    return nullptr;
  }
  return &g_card.sub[s];
}

int fail(int errnum) {
  g_card.last_errno = errnum;
  errno = errnum;
  return -1;
}

// One INSN_READ or INSN_WRITE of one sample on an analog channel.
bool execute(comedi_insn& insn) {
  if (insn.subdev >= FAKE_COMEDI_MAX_SUBDEVICES || insn.n != 1) return false;
  Subdevice& s = g_card.sub[insn.subdev];
  const unsigned chan = CR_CHAN(insn.chanspec), range = CR_RANGE(insn.chanspec);
  if (chan >= s.n_channels || range >= s.n_ranges) return false;
  const comedi_range& r = s.ranges[range];
  if (insn.insn == INSN_READ && s.type == COMEDI_SUBD_AI) {
    const Input& in = s.in[chan];
    long code = in.exact ? static_cast<long>(in.code)
                         : static_cast<long>(comedi_from_phys(in.volts, const_cast<comedi_range*>(&r), s.maxdata));
    static const int kPattern[4] = {-1, 0, 1, 0};
    if (!in.exact) code += kPattern[g_card.reads % 4] * static_cast<long>(in.dither);
    insn.data[0] = static_cast<lsampl_t>(std::clamp(code, 0L, static_cast<long>(s.maxdata)));
    return true;
  }
  if (insn.insn == INSN_WRITE && s.type == COMEDI_SUBD_AO) {
    Output& out = s.out[chan];
    const lsampl_t code = std::min(insn.data[0], s.maxdata);
    out.min_code = out.written ? std::min(out.min_code, code) : code;
    out.max_code = out.written ? std::max(out.max_code, code) : code;
    out.code = code;
    out.range = range;
    out.written = true;
    return true;
  }
  return false;
}

}  // namespace

extern "C" {

// ---- the script ----
void fake_comedi_reset(void) { default_card(); }

void fake_comedi_set_subdevice(unsigned s, int type, unsigned n_channels, lsampl_t maxdata) {
  if (s >= FAKE_COMEDI_MAX_SUBDEVICES) return;
  g_card.sub[s].type = type;
  g_card.sub[s].n_channels = std::min<unsigned>(n_channels, FAKE_COMEDI_MAX_CHANNELS);
  g_card.sub[s].maxdata = maxdata;
}

void fake_comedi_set_ranges(unsigned s, const comedi_range* ranges, unsigned n) {
  if (s >= FAKE_COMEDI_MAX_SUBDEVICES) return;
  g_card.sub[s].n_ranges = std::min<unsigned>(n, FAKE_COMEDI_MAX_RANGES);
  for (unsigned i = 0; i < g_card.sub[s].n_ranges; ++i) g_card.sub[s].ranges[i] = ranges[i];
}

void fake_comedi_set_input_volts(unsigned s, unsigned c, double volts, unsigned dither_codes) {
  if (s >= FAKE_COMEDI_MAX_SUBDEVICES || c >= FAKE_COMEDI_MAX_CHANNELS) return;
  g_card.sub[s].in[c] = Input{volts, dither_codes, false, 0};
}

void fake_comedi_set_input_code(unsigned s, unsigned c, lsampl_t code) {
  if (s >= FAKE_COMEDI_MAX_SUBDEVICES || c >= FAKE_COMEDI_MAX_CHANNELS) return;
  g_card.sub[s].in[c] = Input{0.0, 0, true, code};
}

static const Output* output(unsigned s, unsigned c) {
  if (s >= FAKE_COMEDI_MAX_SUBDEVICES || c >= FAKE_COMEDI_MAX_CHANNELS) return nullptr;
  return &g_card.sub[s].out[c];
}

lsampl_t fake_comedi_output_code(unsigned s, unsigned c) { return output(s, c) ? output(s, c)->code : 0; }
lsampl_t fake_comedi_output_min_code(unsigned s, unsigned c) { return output(s, c) ? output(s, c)->min_code : 0; }
lsampl_t fake_comedi_output_max_code(unsigned s, unsigned c) { return output(s, c) ? output(s, c)->max_code : 0; }

double fake_comedi_output_volts(unsigned s, unsigned c) {
  const Output* o = output(s, c);
  if (!o || !o->written) return std::nan("");
  const Subdevice& sub = g_card.sub[s];
  const comedi_range& r = sub.ranges[o->range];
  return r.min + (r.max - r.min) * static_cast<double>(o->code) / static_cast<double>(sub.maxdata);
}

void fake_comedi_fail_reads(long first, long count, int errnum) { g_card.fail_read = Failure{first, count, errnum}; }
void fake_comedi_fail_writes(long first, long count, int errnum) { g_card.fail_write = Failure{first, count, errnum}; }
void fake_comedi_fail_open(int errnum) { g_card.open_errno = errnum; }
long fake_comedi_read_calls(void) { return g_card.reads; }
long fake_comedi_write_calls(void) { return g_card.writes; }
int fake_comedi_open_handles(void) { return g_card.open_handles; }

void fake_comedi_set_read_hook(fake_comedi_hook hook, void* user) {
  g_card.hook = hook;
  g_card.hook_user = user;
}

// ---- comedilib ----
comedi_t* comedi_open(const char* path) {
  struct stat st {};
  if (!path || ::stat(path, &st) != 0) {
    fail(ENOENT);
    return nullptr;
  }
  if (g_card.open_errno != 0) {
    fail(g_card.open_errno);
    return nullptr;
  }
  g_card.handle.open = 1;
  ++g_card.open_handles;
  return &g_card.handle;
}

int comedi_close(comedi_t* it) {
  if (!valid_handle(it)) return fail(EBADF);
  if (--g_card.open_handles == 0) g_card.handle.open = 0;
  return 0;
}

int comedi_errno(void) { return g_card.last_errno; }
const char* comedi_strerror(int errnum) { return std::strerror(errnum); }
void comedi_perror(const char* s) { std::fprintf(stderr, "%s: %s\n", s ? s : "", std::strerror(g_card.last_errno)); }

enum comedi_oor_behavior comedi_set_global_oor_behavior(enum comedi_oor_behavior behavior) {
  const comedi_oor_behavior old = g_card.oor;
  g_card.oor = behavior;
  return old;
}

int comedi_get_n_subdevices(comedi_t* it) { return valid_handle(it) ? FAKE_COMEDI_MAX_SUBDEVICES : fail(EBADF); }

int comedi_get_subdevice_type(comedi_t* it, unsigned int s) {
  const Subdevice* sub = subdevice(it, s);
  return sub ? sub->type : -1;
}

int comedi_get_n_channels(comedi_t* it, unsigned int s) {
  const Subdevice* sub = subdevice(it, s);
  return sub ? static_cast<int>(sub->n_channels) : -1;
}

lsampl_t comedi_get_maxdata(comedi_t* it, unsigned int s, unsigned int chan) {
  const Subdevice* sub = subdevice(it, s);
  if (!sub || chan >= sub->n_channels) return 0;
  return sub->maxdata;
}

int comedi_get_n_ranges(comedi_t* it, unsigned int s, unsigned int chan) {
  const Subdevice* sub = subdevice(it, s);
  if (!sub || chan >= sub->n_channels) return fail(EINVAL);
  return static_cast<int>(sub->n_ranges);
}

comedi_range* comedi_get_range(comedi_t* it, unsigned int s, unsigned int chan, unsigned int range) {
  Subdevice* sub = subdevice(it, s);
  if (!sub || chan >= sub->n_channels || range >= sub->n_ranges) {
    fail(EINVAL);
    return nullptr;
  }
  return &sub->ranges[range];
}

int comedi_find_range(comedi_t* it, unsigned int s, unsigned int chan, unsigned int unit, double min, double max) {
  const Subdevice* sub = subdevice(it, s);
  if (!sub || chan >= sub->n_channels) return fail(EINVAL);
  int best = -1;
  for (unsigned i = 0; i < sub->n_ranges; ++i) {
    const comedi_range& r = sub->ranges[i];
    if (r.unit != unit || r.min > min || r.max < max) continue;
    if (best < 0 || r.max - r.min < sub->ranges[best].max - sub->ranges[best].min) best = static_cast<int>(i);
  }
  return best >= 0 ? best : fail(EINVAL);
}

double comedi_to_phys(lsampl_t data, comedi_range* rng, lsampl_t maxdata) {
  if (!rng || maxdata == 0) return std::nan("");
  if ((data == 0 || data == maxdata) && g_card.oor == COMEDI_OOR_NAN) return std::nan("");
  return rng->min + (rng->max - rng->min) * static_cast<double>(data) / static_cast<double>(maxdata);
}

lsampl_t comedi_from_phys(double data, comedi_range* rng, lsampl_t maxdata) {
  if (!rng || maxdata == 0) return 0;
  const double s = (data - rng->min) / (rng->max - rng->min) * static_cast<double>(maxdata);
  if (!(s >= 0.0)) return 0;
  if (s > static_cast<double>(maxdata)) return maxdata;
  return static_cast<lsampl_t>(std::floor(s + 0.5));
}

// All reads or all writes per list, as the backend builds them; returns the instructions done.
int comedi_do_insnlist(comedi_t* it, comedi_insnlist* list) {
  if (!valid_handle(it) || !list) return fail(EBADF);
  const bool reading = list->n_insns > 0 && list->insns[0].insn == INSN_READ;
  const long call = reading ? g_card.reads++ : g_card.writes++;
  if (reading && g_card.hook) g_card.hook(call, g_card.hook_user);
  const Failure& f = reading ? g_card.fail_read : g_card.fail_write;
  if (f.hits(call)) return fail(f.errnum);
  int done = 0;
  for (unsigned i = 0; i < list->n_insns; ++i) {
    if (!execute(list->insns[i])) return done > 0 ? done : fail(EINVAL);
    ++done;
  }
  return done;
}

int comedi_data_read(comedi_t* it, unsigned int s, unsigned int chan, unsigned int range, unsigned int aref,
                     lsampl_t* data) {
  comedi_insn insn{INSN_READ, 1, data, s, CR_PACK(chan, range, aref), {0, 0, 0}};
  comedi_insnlist list{1, &insn};
  return comedi_do_insnlist(it, &list) == 1 ? 1 : -1;
}

int comedi_data_write(comedi_t* it, unsigned int s, unsigned int chan, unsigned int range, unsigned int aref,
                      lsampl_t data) {
  comedi_insn insn{INSN_WRITE, 1, &data, s, CR_PACK(chan, range, aref), {0, 0, 0}};
  comedi_insnlist list{1, &insn};
  return comedi_do_insnlist(it, &list) == 1 ? 1 : -1;
}

}  // extern "C"
