#pragma once

// One DDS domain per test case, so that tests running in parallel never see
// each other's participants. Add new ones here; never reuse a number.

namespace armada::test::domain {

constexpr int locators_participants = 110;
constexpr int locators_endpoints = 111;
constexpr int pubsub_processes = 112;
constexpr int doctor_both_roles = 113;
constexpr int doctor_json = 114;
constexpr int participant_entities = 115;
constexpr int hostile_samples = 116;
constexpr int environment_domain = 117;
constexpr int late_reader = 118;
constexpr int reader_callback = 119;
constexpr int bad_profile = 120;
constexpr int inconsistent_qos = 121;
constexpr int float_service_end_to_end = 122;
constexpr int float_service_restart = 123;
constexpr int float_service_bad_input = 124;
constexpr int float_service_behind = 125;
constexpr int float_service_no_library = 126;
constexpr int float_bench = 127;
constexpr int dispatch_fleet = 128;
constexpr int dispatch_kill = 129;
constexpr int dispatch_standby = 130;
constexpr int dispatch_operator_lost = 131;
constexpr int dispatch_bad_requests = 132;
constexpr int robot_clean_episode = 133;
constexpr int robot_alert_takeover = 134;
constexpr int robot_operator_lost = 135;
constexpr int robot_teleop_commands = 136;
constexpr int robot_killed = 137;
constexpr int robot_systemd = 138;
constexpr int operator_console = 139;
constexpr int record_round_trip = 140;
constexpr int record_killed = 141;
constexpr int record_unwritable = 142;
constexpr int record_session = 143;
constexpr int discovery_server_fleet = 144;
constexpr int discovery_server_doctor = 145;
constexpr int secured_fleet = 146;
constexpr int multi_host = 147;
constexpr int demo_run = 148;
constexpr int supervised_fleet = 149;
constexpr int adaptation_study = 150;
constexpr int live_stac = 151;
constexpr int robot_false_alarm = 152;
constexpr int reviewer_process = 153;
constexpr int robot_planar_episode = 154;
constexpr int sim_view = 155;  // no DDS: its X display number is 100 + this
constexpr int python_fleet = 156;
constexpr int driver_silent = 157;
constexpr int policy_silent = 158;
constexpr int torchscript_external = 159;
constexpr int backend_plugin = 160;
constexpr int driver_bad_samples = 161;
constexpr int cyclone_interop = 162;
constexpr int driver_stall = 163;
constexpr int cyclone_queue = 164;
constexpr int installed_plugin = 165;
constexpr int throwing_plugin = 166;
constexpr int python_fleet_served = 167;
constexpr int disk_full = 168;
constexpr int dispatch_systemd = 169;
constexpr int dispatch_kill_long_lease = 170;
constexpr int dispatch_standby_long_lease = 171;
constexpr int chaos = 172;
constexpr int operator_dies_alone = 173;
constexpr int insiders = 174;
constexpr int forged_sources = 175;
constexpr int duplicate_operator = 176;
constexpr int insecure_profile = 177;
constexpr int reader_partitions = 178;
constexpr int exclusive_identity = 179;
constexpr int chaos_float = 180;
constexpr int float_service_verdicts = 181;
constexpr int dispatch_operator_stalled = 182;
constexpr int dispatch_operator_restarted = 183;
constexpr int record_slow_stream = 184;

}  // namespace armada::test::domain
