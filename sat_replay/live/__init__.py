"""Field-trial mode: a live MAVLink link as a mission source (``sat-replay record``).

A ground station in the loop, as at Ny-Ålesund (3.7.2): telemetry of every vehicle on the link is
recorded into a mission log of the usual format (with every packet kept raw), virtual targets fly
under the real UAVs or real detections arrive from an image-processing program, a planner runs
on the observers' estimates, and, only when asked (``--guide``), its plans are sent to the
autopilots inside an operating area. docs/field-trials.md says how to run it.

One concept a module: :mod:`.clock` (mission time on the wall clock), :mod:`.link` (the
pymavlink connection, its thread, link health), :mod:`.telemetry` (MAVLink messages -> UAV
states, fixes and events), :mod:`.world` (the live world and its parameters),
:mod:`.detections_feed` (the UDP detection wire format), :mod:`.fence` (the operating area),
:mod:`.guidance` (mission upload and guided repositioning), :mod:`.source` (the live
:class:`~sat_replay.mission.source.Source`), :mod:`.status` (the live status line),
:mod:`.record` (a recording session end to end) and :mod:`.sim_vehicle` (a simulated ArduPlane
behind a MAVLink endpoint, for dry runs and tests). pymavlink is imported only inside this
package, and only when a link is opened.
"""
