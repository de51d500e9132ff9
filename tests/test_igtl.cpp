// The OpenIGTLink output over real sockets: a client built on libopenigtlink receives, during a
// simulated session with a full occlusion, the model POLYDATA (every point), a STRING per
// frame, TRANSFORMs for TRACKING frames only that equal the session's poses to float precision,
// and STATUS following TRACKING -> LOST -> TRACKING; OpenIGTLink's own ReceiveClient example
// prints what it received; a client that never reads loses messages (counted) while the others
// get everything.
#include <gtest/gtest.h>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlPolyDataMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/igtl/igtl_sink.hpp"
#include "easyreg/io/anatomy_io.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "test_support.hpp"

namespace easyreg::igtl {
namespace {

using namespace std::chrono_literals;

struct Shared {
    TriangleMesh mesh;
    PointCloud model;
    std::shared_ptr<const CameraModel> camera;
};

const Shared& shared() {
    static const Shared s = [] {
        Shared d;
        d.mesh = load_anatomy_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
        d.model = prepare_model_from_mesh(d.mesh).cloud;
        d.camera = load_camera(test::bundled_data("ahat/ahat_lut_sttar.npy"));
        return d;
    }();
    return s;
}

/// The static demo scene with a drape over the whole anatomy from 1.0 to 1.8 s.
sim::Scenario occluded_scene(int frames) {
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = frames;
    sim::Occluder drape;
    drape.center_mm = sc.T_world_model(0.0) * bounding_box(shared().model.points).center() + Vec3(0, -60, 110);
    drape.radii_mm = Vec3(220, 120, 15);
    drape.material = "drape";
    drape.appear_s = 1.0;
    drape.disappear_s = 1.8;
    sc.occluders.push_back(drape);
    return sc;
}

struct Received {
    struct Transform {
        std::string name;
        Eigen::Matrix4d matrix;
    };
    std::vector<Transform> transforms;
    std::vector<nlohmann::json> quality;       ///< STRING AnatomyPoseQuality
    std::vector<std::string> order;            ///< "q:STATE" and "t:NAME", in arrival order
    std::vector<std::pair<int, std::string>> status;  ///< code, status string
    std::map<std::string, std::vector<int>> polydata_points;
};

/// Reads messages with libopenigtlink until the server closes the connection.
Received receive_all(::igtl::ClientSocket* socket) {
    Received out;
    auto header = ::igtl::MessageHeader::New();
    while (true) {
        header->InitPack();
        if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) break;
        header->Unpack();
        const std::string type = header->GetDeviceType(), name = header->GetDeviceName();
        auto body = [&](auto msg) {
            msg->SetMessageHeader(header);
            msg->AllocatePack();
            socket->Receive(msg->GetPackBodyPointer(), msg->GetPackBodySize());
            EXPECT_TRUE(msg->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY) << type << " " << name << ": CRC";
            return msg;
        };
        if (type == "TRANSFORM") {
            auto m = body(::igtl::TransformMessage::New());
            ::igtl::Matrix4x4 M;
            m->GetMatrix(M);
            Received::Transform t{name, Eigen::Matrix4d::Zero()};
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) t.matrix(r, c) = M[r][c];
            out.transforms.push_back(t);
            out.order.push_back("t:" + name);
        } else if (type == "STRING") {
            auto m = body(::igtl::StringMessage::New());
            out.quality.push_back(nlohmann::json::parse(m->GetString()));
            out.order.push_back("q:" + out.quality.back()["state"].get<std::string>());
        } else if (type == "STATUS") {
            auto m = body(::igtl::StatusMessage::New());
            out.status.emplace_back(m->GetCode(), m->GetStatusString());
        } else if (type == "POLYDATA") {
            auto m = body(::igtl::PolyDataMessage::New());
            out.polydata_points[name].push_back(m->GetPoints() ? m->GetPoints()->GetNumberOfPoints() : 0);
        } else {
            ADD_FAILURE() << "unexpected " << type;
            socket->Skip(header->GetBodySizeToRead(), 0);
        }
    }
    return out;
}

/// Collects every processed frame's result, as the session core handed it over.
struct Results : session::SessionSink {
    void on_frame(const session::SessionFrame& f) override {
        if (f.result) results.push_back(*f.result);
    }
    std::vector<FrameResult> results;
};

/// serve's set-up in one process: the session core, the OpenIGTLink sink, the server.
struct Session {
    explicit Session(IgtlParams p = {}) : pipeline(shared().model, shared().camera), core(pipeline) {
        p.port = 0;
        igtl = std::make_shared<IgtlSink>(p, shared().model);
        core.add_sink(igtl, {"openigtlink", 8});
        core.add_sink(results, {"results", 1000});
        net::ServerConfig c;
        c.port = 0;
        server = std::make_unique<net::Server>(c, core);
        server->start();
    }
    void play(const sim::Scenario& sc) {
        const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
        net::SimulatedHeadsetOptions o;
        o.port = server->port();
        (void)net::run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
        server->stop();  // the core closes its sinks: the OpenIGTLink server closes its clients
    }
    TrackingPipeline pipeline;
    session::SessionCore core;
    std::shared_ptr<IgtlSink> igtl;
    std::shared_ptr<Results> results = std::make_shared<Results>();
    std::unique_ptr<net::Server> server;
};

::igtl::ClientSocket::Pointer connect(int port) {
    auto s = ::igtl::ClientSocket::New();
    EXPECT_EQ(s->ConnectToServer("127.0.0.1", port), 0);
    s->SetReceiveTimeout(15000);
    return s;
}

void wait_for_clients(const IgtlSink& sink, std::size_t n) {
    for (int i = 0; i < 100 && sink.clients() < n; ++i) std::this_thread::sleep_for(20ms);
    ASSERT_EQ(sink.clients(), n);
}

TEST(OpenIgtLink, SlicerGetsTheModelPosesAndStateChangesOfAnOccludedSession) {
    Session s;
    auto socket = connect(s.igtl->port());
    wait_for_clients(*s.igtl, 1);
    Received got;
    std::thread reader([&] { got = receive_all(socket); });
    s.play(occluded_scene(135));
    reader.join();

    ASSERT_EQ(got.polydata_points["AnatomyModel"].size(), 1u) << "once per client";
    EXPECT_EQ(got.polydata_points["AnatomyModel"][0], static_cast<int>(shared().model.size()));
    ASSERT_FALSE(got.polydata_points["SceneCloud"].empty());
    EXPECT_GT(got.polydata_points["SceneCloud"][0], 1000);

    // One STRING per processed frame; TRANSFORMs only right after a TRACKING one.
    const auto& results = s.results->results;
    ASSERT_EQ(got.quality.size(), results.size());
    std::string last_state;
    for (const auto& o : got.order) {
        if (o.rfind("q:", 0) == 0) last_state = o.substr(2);
        else EXPECT_EQ(last_state, "TRACKING") << o << " after a " << last_state << " frame";
    }
    // AnatomyToCamera equals each TRACKING frame's pose, in order, to float precision.
    std::vector<Eigen::Matrix4d> to_camera, to_world;
    for (const auto& t : got.transforms) {
        if (t.name == "AnatomyToCamera") to_camera.push_back(t.matrix);
        if (t.name == "AnatomyToWorld") to_world.push_back(t.matrix);
    }
    std::vector<const FrameResult*> tracked;
    for (const auto& r : results)
        if (r.pose_valid) tracked.push_back(&r);
    ASSERT_EQ(to_camera.size(), tracked.size());
    ASSERT_EQ(to_world.size(), tracked.size()) << "the simulated headset sends rig poses";
    for (std::size_t i = 0; i < tracked.size(); ++i) {
        const Eigen::Matrix4d d = to_camera[i] - tracked[i]->T_camera_model.matrix();
        const Eigen::Matrix4d w = to_world[i] - tracked[i]->T_world_model->matrix();
        const double rotation_diff = d.block(0, 0, 3, 3).cwiseAbs().maxCoeff();
        const double translation_diff_mm = d.block(0, 3, 3, 1).cwiseAbs().maxCoeff();
        const double world_translation_diff_mm = w.block(0, 3, 3, 1).cwiseAbs().maxCoeff();
        EXPECT_LT(rotation_diff, 1e-6);
        EXPECT_LT(translation_diff_mm, 1e-3);
        EXPECT_LT(world_translation_diff_mm, 1e-3);
    }
    // STATUS: SEARCHING on connect, TRACKING, LOST under the drape, TRACKING again.
    std::vector<std::string> states;
    for (const auto& [code, text] : got.status) states.push_back(text.substr(0, text.find(':')));
    ASSERT_GE(states.size(), 4u);
    EXPECT_EQ(states[0], "SEARCHING");
    EXPECT_EQ(states[1], "TRACKING");
    EXPECT_EQ(got.status[1].first, ::igtl::StatusMessage::STATUS_OK);
    const auto lost = std::find(states.begin(), states.end(), "LOST");
    ASSERT_NE(lost, states.end());
    EXPECT_NE(std::find(lost, states.end(), "TRACKING"), states.end()) << "found again after the drape";
}

TEST(OpenIgtLink, AClientThatNeverReadsLosesMessagesAndHoldsUpNobody) {
    IgtlParams p;
    p.max_queued_bytes = 64 * 1024;
    p.socket_send_buffer_bytes = 16 * 1024;
    p.scene_hz = 10;
    p.scene_pixel_stride = 1;  // ~1 MB clouds: far more than a stalled client's buffers hold
    Session s(p);
    // One that never reads, one that leaves mid-message, twenty at once (the cap is 16).
    net::detail::Fd stalled = net::detail::connect_tcp("127.0.0.1", s.igtl->port(), 2s);
    const int small = 1024;
    ::setsockopt(stalled.get(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    {
        // Takes the first bytes of the model POLYDATA, then leaves in the middle of it.
        net::detail::Fd leaver = net::detail::connect_tcp("127.0.0.1", s.igtl->port(), 2s);
        pollfd pfd{leaver.get(), POLLIN, 0};
        std::uint8_t partial[10];
        ASSERT_EQ(::poll(&pfd, 1, 2000), 1);
        ASSERT_EQ(::recv(leaver.get(), partial, sizeof partial, 0), 10);
    }
    std::vector<net::detail::Fd> crowd;
    for (int i = 0; i < 20; ++i) crowd.push_back(net::detail::connect_tcp("127.0.0.1", s.igtl->port(), 2s));
    auto reader_socket = connect(s.igtl->port());
    Received got;
    std::thread reader([&] { got = receive_all(reader_socket); });
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = 90;
    s.play(sc);
    reader.join();
    const IgtlCounts c = s.igtl->counts();
    EXPECT_GT(c.messages_dropped, 0u) << "the stalled client's queue is bounded";
    EXPECT_GE(c.clients_refused, 6u) << "22 connections, 16 allowed";
    EXPECT_EQ(s.core.lifetime_counts().frames_processed, s.results->results.size());
    EXPECT_GE(s.results->results.size(), 85u) << "tracking kept up";
    // The reader may be one of the refused if it came last: then it got nothing at all.
    if (!got.quality.empty()) EXPECT_EQ(got.quality.size(), s.results->results.size());
}

/// OpenIGTLink's own example client (Debian's openigtlink-examples, built beside the tests).
TEST(OpenIgtLink, ItsOwnReceiveClientExamplePrintsTransformsAndStatus) {
    Session s;
    const std::string cmd = std::string(EASYREG_IGTL_RECEIVE_CLIENT) + " 127.0.0.1 " + std::to_string(s.igtl->port()) + " 2>&1";
    std::string output;
    std::thread client([&] {
        FILE* p = ::popen(cmd.c_str(), "r");
        ASSERT_NE(p, nullptr);
        char buf[4096];
        while (std::fgets(buf, sizeof buf, p)) output += buf;
        EXPECT_EQ(::pclose(p), 0);
    });
    wait_for_clients(*s.igtl, 1);
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = 45;
    s.play(sc);
    client.join();
    auto count = [&](const std::string& what) {
        std::size_t n = 0;
        for (auto at = output.find(what); at != std::string::npos; at = output.find(what, at + 1)) ++n;
        return n;
    };
    // The example prints a message's contents only when its CRC checks out.
    const std::size_t transforms = count("Receiving TRANSFORM data type.");
    EXPECT_GE(transforms, 40u) << output.substr(0, 2000);
    EXPECT_EQ(count("Receiving TRANSFORM data type.\n=============\n"), transforms);
    const std::size_t statuses = count("Receiving STATUS data type.");
    EXPECT_GE(statuses, 2u) << "SEARCHING, then TRACKING";
    EXPECT_EQ(count("Receiving STATUS data type.\n========== STATUS =========="), statuses);
    EXPECT_NE(output.find("Status    : TRACKING"), std::string::npos);
    EXPECT_GE(count("Receiving STRING data type."), 40u);
    EXPECT_EQ(output.find("Cannot connect"), std::string::npos);
}

}  // namespace
}  // namespace easyreg::igtl
