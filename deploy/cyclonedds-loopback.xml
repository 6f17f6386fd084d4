<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS 0.10 configuration for a stack on one host (docs/deploy.md):
  loopback only, no multicast, unicast discovery of the participants on
  127.0.0.1. Every service and every test uses it (CYCLONEDDS_URI=file://...),
  so that nothing is ever sent on eth0. Domain id="any": it applies to every
  domain id, so that tests can each take a domain of their own.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Unicast discovery probes the ports of participant indices
           0..MaxAutoParticipantIndex; the default of 9 fails past about
           nine processes. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- A participant that stops (SIGKILL) is dropped 2 s after its last
           message instead of 10 s: until then its readers stay matched and
           the writers keep resending to them. -->
      <LeaseDuration>2 s</LeaseDuration>
    </Discovery>
    <Internal>
      <!-- The services do their work in data-available listeners, on
           Cyclone's receive thread, which is also the thread that takes in
           the acknowledgements of their writers. A reliable writer whose
           unacknowledged data passes the high-water mark blocks until acks
           bring it down: on the receive thread that would wait for itself
           (max_blocking_time, then the write fails). A fixed mark (instead
           of the adaptive one starting at 30 kB) keeps writes from
           blocking: a lagging reader (free-running) or a dead one (until
           its lease ends) just lets the history grow, by up to 4 MB of
           samples. It is not higher because a writer that writes without
           pause asks for acknowledgements only once half the mark is
           unacknowledged, so each busy writer keeps about that much
           (docs/architecture.md, "Memory"). -->
      <Watermarks>
        <WhcAdaptive>false</WhcAdaptive>
        <WhcHigh>8 MB</WhcHigh>
        <WhcHighInit>8 MB</WhcHighInit>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
