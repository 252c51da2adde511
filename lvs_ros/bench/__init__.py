"""`lvs bench`: how much the pipeline and the control law cost on this machine.

pipeline      the real node graph (or its camera replaced by a pre-rendered one) with a monitor
              node of its own: frames, loss, latency from the image stamp to the joint command,
              CPU per node
monitor       that monitor, run as a process of its own
synthetic_camera  stereo_camera that renders once and republishes: transport without rendering
offline       in-process costs: control law steps, the fits, tracking and rendering per frame
procstat      psutil readings: CPU time per process and for the machine, memory, load, machine facts
report        the Markdown report
"""
