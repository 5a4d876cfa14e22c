<?xml version="1.0" encoding="UTF-8" ?>
<!--
  armada participant profile "armada_loopback": everything stays on this host.
  The default for tests, benchmarks and the demo.
  - No built-in transports (they would multicast on every interface).
  - SHM between processes, UDPv4 bound to 127.0.0.1 only.
  - Discovery by unicast to the initial peer 127.0.0.1; no multicast locator at all.
  - maxInitialPeersRange 32: one host runs 20+ participants (3 robots, services,
    operators, recorder, CLI tools); the default of 4 would leave most undiscovered.
  "armada_loopback_udp" ("loopback-udp"): the same without SHM, for a process
  that is restarted after a crash. Fast DDS 2.9.1's SHM transport lets a
  restarted process reset the killed one's "zombie" port while its peers keep
  writing into the removed segment, so the restarted process receives nothing
  (measured here: the second restart of a SIGKILLed dispatcher saw no sample
  in 60 s; upstream fix eProsima/Fast-DDS#4728, not in Debian 12).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>armada_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>armada_loopback_shm</transport_id>
        <type>SHM</type>
        <!-- 4 MiB: the 512 KiB default overflows with 13 topics and camera frames in flight. -->
        <segment_size>4194304</segment_size>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="armada_loopback">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>armada_loopback_shm</transport_id>
          <transport_id>armada_loopback_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <!-- A crashed process is noticed within 4 s, not the default 20 s. -->
            <leaseDuration><sec>4</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="armada_loopback_udp">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>armada_loopback_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>4</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="armada_loopback_long_lease">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>armada_loopback_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <!-- lan.xml's lease: fault timings tested as they are on a LAN. -->
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
