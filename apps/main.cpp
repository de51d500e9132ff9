// easyreg: markerless registration and tracking for HoloLens 2 AHAT depth — one binary,
// one subcommand per job.
#include <spdlog/spdlog.h>

#include <iostream>

#include "cli_common.hpp"

int main(int argc, char** argv) {
    using namespace easyreg::cli;
    CLI::App app{"EasyREG: markerless registration and tracking of anatomy with the HoloLens 2 "
                 "AHAT depth camera"};
    app.set_version_flag("--version", EASYREG_VERSION);
    app.require_subcommand(1);
    app.add_flag_callback("-v,--verbose", [] { spdlog::set_level(spdlog::level::debug); },
                          "log more detail to stderr");
    register_prepare(app);
    register_simulate(app);
    register_inspect(app);
    register_export(app);
    register_bench(app);
    register_calibrate(app);
    register_serve(app);
    register_eval(app);
    register_replay(app);
    register_import_hl2ss(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return kUsage;
    }
    return recorded_exit_code();
}
