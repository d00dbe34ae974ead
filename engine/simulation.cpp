#include "engine/simulation.hpp"

#include "engine/files.hpp"
#include "engine/isa.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <sstream>

namespace pmf {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::string csv_row(const std::vector<double>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (i) s += ',';
        s += fmt(v[i]);
    }
    return s + '\n';
}

struct Clock {
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

class Progress {
  public:
    Progress(bool quiet, double every) : m_quiet(quiet), m_tty(isatty(2)), m_every(every) {}
    void update(const Simulation& s, double t_end, double wall, bool force = false) {
        if (m_quiet) return;
        const double since = wall - m_last;
        if (!force && since < (m_tty ? 0.1 : m_every)) return;
        m_last = wall;
        const double frac = std::clamp(s.time() / t_end, 0.0, 1.0);
        const double eta = frac > 0 ? wall * (1 - frac) / frac : 0;
        char line[256];
        std::snprintf(line, sizeof line, "step %ld  t = %.6g  dt = %.3g  wall %.1fs  ETA %.1fs%s%s", s.step(), s.time(),
                      s.dt(), wall, eta, s.step_note().empty() ? "" : "  ", s.step_note().c_str());
        if (m_tty) {
            const int w = 24, filled = int(frac * w);
            std::fprintf(stderr, "\r[%.*s%*s] %3.0f%%  %s\033[K", filled, "########################", w - filled, "",
                         100 * frac, line);
        } else {
            std::fprintf(stderr, "pmflow: %3.0f%% %s\n", 100 * frac, line);
        }
        std::fflush(stderr);
    }
    void done() {
        if (!m_quiet && m_tty) std::fprintf(stderr, "\n");
    }

  private:
    bool m_quiet, m_tty;
    double m_every, m_last = -1e300;
};

} // namespace

int run_simulation(Simulation& sim, const Scene& scene, const RunOptions& o) {
    const double t_end = scene.get_real("time.end");
    const long max_steps = scene.get_int("time.max_steps");
    const long diag_every = scene.get_int("output.diagnostics_every");
    const long ckpt_every = scene.get_int("output.checkpoint_every");
    const double out_dt = scene.get_real("output.fields_interval");
    const double progress_every = scene.get_real("output.progress_seconds");
    const std::string dir = o.out;
    const std::string ckpt_file = dir + "/checkpoint.bin";

    OutputWriter writer(dir);
    std::string csv;
    const auto names = sim.diagnostic_names();
    for (std::size_t i = 0; i < names.size(); ++i) csv += (i ? "," : "") + names[i];
    csv += "\n";
    double next_out = out_dt > 0 ? out_dt : t_end;
    long restarted_from = -1;

    if (!o.restart.empty()) {
        const Checkpoint c = Checkpoint::read(o.restart + "/checkpoint.bin");
        sim.load(c);
        csv = c.get_string("run.csv");
        next_out = c.get_value<double>("run.next_output");
        writer.restore(c.get_string("run.output"), sim.step());
        restarted_from = sim.step();
    }
    write_atomically(dir + "/scene.toml", [&](std::ostream& os) { os << scene.toml() << "\n"; });

    auto save_csv = [&] { write_atomically(dir + "/diagnostics.csv", [&](std::ostream& os) { os << csv; }); };
    auto checkpoint = [&] {
        Checkpoint c;
        sim.save(c);
        c.put_string("run.csv", csv);
        c.put_value("run.next_output", next_out);
        c.put_string("run.output", writer.state());
        c.put_string("run.scene", scene.toml());
        c.write(ckpt_file);
        save_csv();
    };
    auto frame = [&] {
        OutputFrame f;
        sim.output(f);
        writer.write(f, sim.step(), sim.time());
    };
    Clock clock;
    Progress progress(o.quiet, progress_every);
    std::string status = "completed", message;
    long last_diag = -1, last_frame = -1;

    auto summary = [&] {
        JsonWriter w;
        w.begin_object();
        w.field("status", status);
        if (!message.empty()) w.field("message", message);
        w.field("driver", scene.driver()).field("scene_file", scene.file());
        w.key("scene").raw(scene.json());
        w.key("effects").begin_array();
        for (const auto& e : sim.effects()) w.value(e);
        w.end_array();
        w.key("phases").begin_array();
        for (const auto& p : sim.timers().entries()) {
            w.begin_object().field("name", p.name).field("seconds", p.seconds).field("calls", p.calls).end_object();
        }
        w.end_array();
        w.field("threads", omp_get_max_threads()).field("isa", std::string(to_string(active_isa())));
        w.field("git_revision", o.git_revision.empty() ? std::string("unknown") : o.git_revision);
        w.field("steps", sim.step()).field("time", sim.time()).field("wall_seconds", clock.seconds());
        if (restarted_from >= 0) w.field("restarted_from_step", restarted_from);
        w.key("final").begin_object();
        const auto v = sim.diagnostics();
        for (std::size_t i = 0; i < names.size() && i < v.size(); ++i) w.field(names[i], v[i]);
        w.end_object();
        w.key("metrics").begin_object();
        sim.metrics(w);
        w.end_object();
        w.end_object();
        write_atomically(dir + "/summary.json", [&](std::ostream& os) { os << w.str() << "\n"; });
    };

    if (restarted_from < 0) {
        csv += csv_row(sim.diagnostics());
        last_diag = sim.step();
        frame();
        last_frame = sim.step();
        checkpoint();
    }
    g_interrupted = 0;
    auto previous = std::signal(SIGINT, on_sigint);
    const double eps = 1e-12 * std::max(1.0, t_end);
    int result = run_ok;
    // The run cannot go on with finite numbers: say where, keep the last good checkpoint.
    auto stop_non_finite = [&](const std::string& what) {
        status = "non-finite";
        char b[512];
        std::snprintf(b, sizeof b, "step %ld (t = %.9g): %s; the last good checkpoint is %s", sim.step(), sim.time(),
                      what.c_str(), ckpt_file.c_str());
        message = b;
        std::fprintf(stderr, "\npmflow: %s\n", b);
        result = run_non_finite;
    };
    while (sim.time() < t_end - eps && sim.step() < max_steps) {
        const double target = std::min(t_end, next_out);
        try {
            sim.advance(target - sim.time());
        } catch (const Error& e) {
            // A driver that cannot go on (a stability limit, a solver failure): stop cleanly, keep
            // the last good checkpoint and say why in summary.json.
            status = "failed";
            message = "step " + std::to_string(sim.step() + 1) + ": " + e.what();
            std::fprintf(stderr, "\npmflow: %s; the last good checkpoint is %s\n", message.c_str(), ckpt_file.c_str());
            result = run_failed;
            break;
        }
        if (auto bad = sim.non_finite()) {
            stop_non_finite(bad->field + " is not finite at " + bad->location);
            break;
        }
        // A step that did not advance time (Δt collapsed to 0, or not finite) would loop forever.
        if (!(sim.dt() > 1e-14 * std::max(1.0, t_end)) || !std::isfinite(sim.dt())) {
            char b[64];
            std::snprintf(b, sizeof b, "the time step collapsed to %.3g", sim.dt());
            stop_non_finite(b);
            break;
        }
        if (sim.step() % diag_every == 0) {
            const auto row = sim.diagnostics();
            csv += csv_row(row);
            last_diag = sim.step();
            // a diagnostic that is not finite means a mesh field is not (the particles may still be)
            const auto bad = std::find_if(row.begin(), row.end(), [](double v) { return !std::isfinite(v); });
            if (bad != row.end()) {
                const std::size_t k = std::size_t(bad - row.begin());
                char b[256];
                std::snprintf(b, sizeof b, "diagnostic '%s' is %g", k < names.size() ? names[k].c_str() : "?", *bad);
                stop_non_finite(b);
                break;
            }
        }
        if (sim.time() >= next_out - eps) {
            frame();
            last_frame = sim.step();
            next_out = out_dt > 0 ? next_out + out_dt : t_end;
        }
        if (ckpt_every > 0 && sim.step() % ckpt_every == 0) checkpoint();
        progress.update(sim, t_end, clock.seconds());
        if (g_interrupted) {
            status = "interrupted";
            message = "SIGINT at step " + std::to_string(sim.step()) + "; checkpoint written, continue with --restart";
            checkpoint();
            std::fprintf(stderr, "\npmflow: %s\n", message.c_str());
            result = run_interrupted;
            break;
        }
    }
    std::signal(SIGINT, previous);
    if (result == run_ok) {
        if (last_diag != sim.step()) csv += csv_row(sim.diagnostics());
        if (last_frame != sim.step()) frame();
        checkpoint();
        progress.update(sim, t_end, clock.seconds(), true);
    } else if (result == run_non_finite || result == run_failed) {
        save_csv();
    }
    progress.done();
    summary();
    return result;
}

} // namespace pmf
