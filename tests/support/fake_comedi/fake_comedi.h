#ifndef PNEUFORCE_FAKE_COMEDI_H
#define PNEUFORCE_FAKE_COMEDI_H
/* A stand-in for comedilib in tests: libpneuforce_fake_comedi.so exports the comedilib calls
 * rig/src/comedi_backend.cpp makes, with the real <comedilib.h> types and signatures, over a
 * card that a test scripts through the functions below (subdevices, channels, ranges, input
 * voltages, failures) and inspects (output codes, call counts). Linked into a test binary ahead
 * of libcomedi, it is the comedilib the unchanged backend calls (tests/CMakeLists.txt).
 *
 * comedi_open() accepts any path that exists (a test passes a temporary file, which also
 * satisfies the backend's access() check) and refuses others with ENOENT, as the real one does.
 * Not thread-safe: one test drives one card at a time. */
#include <comedilib.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { FAKE_COMEDI_MAX_SUBDEVICES = 4, FAKE_COMEDI_MAX_CHANNELS = 16, FAKE_COMEDI_MAX_RANGES = 4 };

/* The default card, every counter zeroed and every failure cleared:
 *   subdevice 0: analog input, 16 channels, 16 bit, ranges 0 = [-10, 10] V, 1 = [0, 10] V,
 *                2 = [-5, 5] V; every input at 0 V;
 *   subdevice 1: analog output, 2 channels, 16 bit, ranges 0 = [0, 10] V, 1 = [-10, 10] V;
 *   subdevice 2: digital I/O, 8 channels. */
void fake_comedi_reset(void);

/* Reshapes one subdevice: type (COMEDI_SUBD_AI, COMEDI_SUBD_AO, ...), channel count, maxdata;
 * and its ranges (the same for every channel). */
void fake_comedi_set_subdevice(unsigned subdevice, int type, unsigned n_channels, lsampl_t maxdata);
void fake_comedi_set_ranges(unsigned subdevice, const comedi_range* ranges, unsigned n_ranges);

/* What an input reads: `volts`, converted in the range the read asks for (clamped to the rails),
 * plus a dither of -d, 0, +d, 0 codes over successive reads so that no reading repeats
 * exactly (a frozen sensor trips the supervisor); or an exact code. */
void fake_comedi_set_input_volts(unsigned subdevice, unsigned channel, double volts, unsigned dither_codes);
void fake_comedi_set_input_code(unsigned subdevice, unsigned channel, lsampl_t code);

/* The last code written to an output (and the smallest and largest since the reset), and the
 * volts it stands for in the range it was written with. */
lsampl_t fake_comedi_output_code(unsigned subdevice, unsigned channel);
lsampl_t fake_comedi_output_min_code(unsigned subdevice, unsigned channel);
lsampl_t fake_comedi_output_max_code(unsigned subdevice, unsigned channel);
double fake_comedi_output_volts(unsigned subdevice, unsigned channel);

/* comedi_do_insnlist calls that read (resp. write) numbered from 0 since the reset: the calls
 * first..first+count-1 fail with errnum (-1 returned, nothing converted or written). */
void fake_comedi_fail_reads(long first, long count, int errnum);
void fake_comedi_fail_writes(long first, long count, int errnum);
/* comedi_open fails with errnum (0: opens again). */
void fake_comedi_fail_open(int errnum);

long fake_comedi_read_calls(void);
long fake_comedi_write_calls(void);
int fake_comedi_open_handles(void);   /* opened and not closed */

/* Called inside every reading comedi_do_insnlist, with its number: lets a test look at the
 * calling thread from inside the real-time loop (its scheduling policy, locked memory). */
typedef void (*fake_comedi_hook)(long call, void* user);
void fake_comedi_set_read_hook(fake_comedi_hook hook, void* user);

#ifdef __cplusplus
}
#endif
#endif
