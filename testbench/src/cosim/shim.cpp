// The C ABI between `cde cosim` (Rust) and a Verilated design. Generic: signals are found by their
// scope and name in Verilator's public symbol table (the design is verilated with --public-flat-rw),
// so the harness needs no design-specific code beyond the top's `clk` input.
#include "Vtop.h"
#include "verilated.h"
#include "verilated_syms.h"
#ifdef CDE_TRACE
#include "verilated_vcd_c.h"
#endif
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

double sc_time_stamp() { return 0; }

namespace {
struct Sig {
    void* p;
    int type;   // VerilatedVarType
    int width;  // bits
};
struct Port {
    const char* name;
    Sig sig;
};
struct Rtl {
    VerilatedContext* ctx;
    Vtop* top;
    std::vector<Sig> sigs;
    std::vector<Port> ports;
#ifdef CDE_TRACE
    VerilatedVcdC* vcd = nullptr;
#endif
    uint64_t time = 0;
};

uint64_t read_sig(const Sig& s) {
    switch (s.type) {
    case VLVT_UINT8: return *static_cast<const uint8_t*>(s.p);
    case VLVT_UINT16: return *static_cast<const uint16_t*>(s.p);
    case VLVT_UINT32: return *static_cast<const uint32_t*>(s.p);
    case VLVT_UINT64: return *static_cast<const uint64_t*>(s.p);
    case VLVT_WDATA: {  // wider than 64 bits: the low 64 (callers ask for words separately)
        const uint32_t* w = static_cast<const uint32_t*>(s.p);
        return static_cast<uint64_t>(w[0]) | (static_cast<uint64_t>(w[1]) << 32);
    }
    default: return 0;
    }
}
}  // namespace

// The ports reachable without public signals (ports.inc, generated: `PORT(name)` lines).
static void fill_ports(Rtl* r) {
#define PORT(n)                                                                              \
    {                                                                                        \
        size_t sz = sizeof(r->top->n);                                                       \
        int type = sz == 1 ? VLVT_UINT8 : sz == 2 ? VLVT_UINT16 : sz == 4 ? VLVT_UINT32     \
                 : sz == 8 ? VLVT_UINT64 : VLVT_WDATA;                                       \
        r->ports.push_back(Port{#n, Sig{(void*)&r->top->n, type, static_cast<int>(sz * 8)}}); \
    }
#include "ports.inc"
#undef PORT
}

extern "C" {

void* cde_rtl_new() {
    Rtl* r = new Rtl;
    r->ctx = new VerilatedContext;
    r->ctx->debug(0);
    r->ctx->randReset(0);
#ifdef CDE_TRACE
    r->ctx->traceEverOn(true);
#endif
    r->top = new Vtop{r->ctx, "TOP"};
    fill_ports(r);
    return r;
}

void cde_rtl_free(void* h) {
    Rtl* r = static_cast<Rtl*>(h);
#ifdef CDE_TRACE
    if (r->vcd) {
        r->vcd->close();
        delete r->vcd;
    }
#endif
    r->top->final();
    delete r->top;
    delete r->ctx;
    delete r;
}

// The signal `name` in scope `scope` (e.g. "TOP.cde_decoder.fetch", "started"): a handle >= 0 and its
// width, or -1 if there is no such public signal (or it is an array, which the harness does not read).
int cde_rtl_find(void* h, const char* scope, const char* name, int* width) {
    Rtl* r = static_cast<Rtl*>(h);
    if (std::strcmp(scope, "TOP.TOP") == 0)
        for (const Port& p : r->ports)
            if (std::strcmp(p.name, name) == 0) {
                *width = p.sig.width;
                r->sigs.push_back(p.sig);
                return static_cast<int>(r->sigs.size() - 1);
            }
    const VerilatedScope* sc = r->ctx->scopeFind(scope);
    if (!sc) return -1;
    VerilatedVar* v = sc->varFind(name);
    if (!v) return -1;
    if (v->udims() != 0) return -1;
    int type = v->vltype();
    if (type != VLVT_UINT8 && type != VLVT_UINT16 && type != VLVT_UINT32 && type != VLVT_UINT64 &&
        type != VLVT_WDATA)
        return -1;
    Sig s{v->datap(), type, v->packed().elements()};
    *width = s.width;
    r->sigs.push_back(s);
    return static_cast<int>(r->sigs.size() - 1);
}

// The names of every scope, '\n'-separated, into buf (for the harness's notes); the length needed.
size_t cde_rtl_scopes(void* h, char* buf, size_t cap) {
    Rtl* r = static_cast<Rtl*>(h);
    std::string s;
    const VerilatedScopeNameMap* m = r->ctx->scopeNameMap();
    if (m)
        for (const auto& kv : *m) {
            s += kv.first;
            s += '\n';
        }
    if (buf && cap) {
        size_t n = s.size() < cap - 1 ? s.size() : cap - 1;
        std::memcpy(buf, s.data(), n);
        buf[n] = 0;
    }
    return s.size() + 1;
}

uint64_t cde_rtl_get(void* h, int i) { return read_sig(static_cast<Rtl*>(h)->sigs[i]); }

// 32-bit word `k` of a signal (for signals wider than 64 bits).
uint32_t cde_rtl_get_word(void* h, int i, int k) {
    const Sig& s = static_cast<Rtl*>(h)->sigs[i];
    if (s.type == VLVT_WDATA) return static_cast<const uint32_t*>(s.p)[k];
    uint64_t v = read_sig(s);
    return k == 0 ? static_cast<uint32_t>(v) : k == 1 ? static_cast<uint32_t>(v >> 32) : 0;
}

// Many signals at once: out[j] = value of handle idx[j] (low 64 bits).
void cde_rtl_get_many(void* h, const int* idx, int n, uint64_t* out) {
    Rtl* r = static_cast<Rtl*>(h);
    for (int j = 0; j < n; ++j) out[j] = read_sig(r->sigs[idx[j]]);
}

void cde_rtl_set(void* h, int i, uint64_t v) {
    const Sig& s = static_cast<Rtl*>(h)->sigs[i];
    switch (s.type) {
    case VLVT_UINT8: *static_cast<uint8_t*>(s.p) = static_cast<uint8_t>(v); break;
    case VLVT_UINT16: *static_cast<uint16_t*>(s.p) = static_cast<uint16_t>(v); break;
    case VLVT_UINT32: *static_cast<uint32_t*>(s.p) = static_cast<uint32_t>(v); break;
    case VLVT_UINT64: *static_cast<uint64_t*>(s.p) = v; break;
    default: break;
    }
}

void cde_rtl_set_word(void* h, int i, int k, uint32_t v) {
    const Sig& s = static_cast<Rtl*>(h)->sigs[i];
    if (s.type == VLVT_WDATA) static_cast<uint32_t*>(s.p)[k] = v;
}

void cde_rtl_clk(void* h, int level) { static_cast<Rtl*>(h)->top->clk = level ? 1 : 0; }

void cde_rtl_eval(void* h) {
    Rtl* r = static_cast<Rtl*>(h);
    r->top->eval();
#ifdef CDE_TRACE
    if (r->vcd) r->vcd->dump(r->time);
#endif
    r->time += 1;
}

// Starts a VCD of every signal (trace builds only): 1 on success.
int cde_rtl_trace_open(void* h, const char* path) {
#ifdef CDE_TRACE
    Rtl* r = static_cast<Rtl*>(h);
    if (r->vcd) return 0;
    r->vcd = new VerilatedVcdC;
    r->top->trace(r->vcd, 99);
    r->vcd->open(path);
    return r->vcd->isOpen() ? 1 : 0;
#else
    (void)h;
    (void)path;
    return 0;
#endif
}

// Sets the time the next dumps carry (the harness dumps two evaluations a cycle: 10 c and 10 c + 5).
void cde_rtl_set_time(void* h, uint64_t t) { static_cast<Rtl*>(h)->time = t; }

void cde_rtl_trace_close(void* h) {
#ifdef CDE_TRACE
    Rtl* r = static_cast<Rtl*>(h);
    if (r->vcd) {
        r->vcd->close();
        delete r->vcd;
        r->vcd = nullptr;
    }
#else
    (void)h;
#endif
}
}
