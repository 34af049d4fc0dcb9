/* QEMU TCG plugin (host shared object) for qemu-aarch64 7.2: counts the guest instructions
 * executed between calls of tvp_bench_region_begin() and tvp_bench_region_end() (two
 * empty functions of the benchmark programs in bench/), and attributes them to the
 * program's own functions (the first instruction's ELF symbol of each translated block;
 * code in shared libraries, which qemu has no symbols for, is "[shared libraries]").
 * Debian's qemu-user ships no plugins (no libinsn.so); this is the instruction count of
 * QEMU's contrib "insn" plugin plus region markers, written against the plugin ABI that
 * qemu-aarch64 exports (version 1). Build and use (bench/measure-cost.sh does both):
 *
 *   cc -shared -fPIC -O2 -o insn_count.so bench/insn_count.c
 *   qemu-aarch64 -L SYSROOT -plugin ./insn_count.so,out=FILE PROGRAM ARGS
 *
 * FILE gets "region_insns N", "region_calls K", "total_insns N" and one
 * "fn INSNS NAME" line per function with instructions inside the regions.
 * Counting is per translated block (inline add of the block's length at its start), so a
 * block left early by an exception would be over-counted; the benchmarks throw none. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- the part of QEMU's plugin API used here (include/qemu/qemu-plugin.h, version 1) --- */
typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
typedef struct qemu_info_t qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS = 0 };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 = 0 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb* tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
const char* qemu_plugin_insn_symbol(const struct qemu_plugin_insn* insn);
__attribute__((visibility("default"))) int qemu_plugin_version = 1;
/* ------------------------------------------------------------------------------------- */

enum { kMaxFns = 4096 };
typedef struct {
  char* name;
  uint64_t count;     /* all executions, updated inline */
  uint64_t at_begin;  /* count when the current region began */
  uint64_t in_region; /* sum over regions */
} Fn;

static Fn fns[kMaxFns];
static int n_fns;
static uint64_t total, total_at_begin, region_total, region_calls;
static int in_region;
static char out_path[4096] = "insn_count.txt";

static Fn* fn_for(const char* name) {
  if (!name) name = "[shared libraries]";
  for (int i = 0; i < n_fns; ++i)
    if (strcmp(fns[i].name, name) == 0) return &fns[i];
  if (n_fns == kMaxFns) return &fns[kMaxFns - 1];
  fns[n_fns].name = strdup(name);
  return &fns[n_fns++];
}

static void region_begin(unsigned int vcpu, void* u) {
  (void)vcpu, (void)u;
  in_region = 1;
  total_at_begin = total;
  for (int i = 0; i < n_fns; ++i) fns[i].at_begin = fns[i].count;
}

static void region_end(unsigned int vcpu, void* u) {
  (void)vcpu, (void)u;
  if (!in_region) return;
  in_region = 0;
  region_total += total - total_at_begin;
  ++region_calls;
  for (int i = 0; i < n_fns; ++i) fns[i].in_region += fns[i].count - fns[i].at_begin;
}

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  const char* sym = qemu_plugin_insn_symbol(qemu_plugin_tb_get_insn(tb, 0));
  /* The markers run before their block's own instructions are counted: begin snapshots
   * before, end closes after the one-instruction "ret" of the empty function. */
  if (sym && strcmp(sym, "tvp_bench_region_begin") == 0)
    qemu_plugin_register_vcpu_tb_exec_cb(tb, region_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
  else if (sym && strcmp(sym, "tvp_bench_region_end") == 0)
    qemu_plugin_register_vcpu_tb_exec_cb(tb, region_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &total, n);
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &fn_for(sym)->count, n);
}

static int by_count(const void* a, const void* b) {
  const Fn *x = a, *y = b;
  return x->in_region < y->in_region ? 1 : x->in_region > y->in_region ? -1 : 0;
}

static void at_exit(qemu_plugin_id_t id, void* u) {
  (void)id, (void)u;
  FILE* f = fopen(out_path, "w");
  if (!f) {
    perror(out_path);
    return;
  }
  fprintf(f, "region_insns %llu\nregion_calls %llu\ntotal_insns %llu\n", (unsigned long long)region_total,
          (unsigned long long)region_calls, (unsigned long long)total);
  qsort(fns, (size_t)n_fns, sizeof fns[0], by_count);
  for (int i = 0; i < n_fns && fns[i].in_region > 0; ++i)
    fprintf(f, "fn %llu %s\n", (unsigned long long)fns[i].in_region, fns[i].name);
  fclose(f);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info,
                                                                int argc, char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i)
    if (strncmp(argv[i], "out=", 4) == 0) snprintf(out_path, sizeof out_path, "%s", argv[i] + 4);
  qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
  qemu_plugin_register_atexit_cb(id, at_exit, NULL);
  return 0;
}
