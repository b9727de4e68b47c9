# The rig driver: backends (simulated rig, Comedi card, scripted), the real-time loop, the
# safety supervisor and the deployment of a controller to a rig with its recording.
pneuforce_library(rig
  SOURCES src/backend.cpp src/rig_config.cpp src/sim_backend.cpp src/scripted_backend.cpp
          src/fault_injector.cpp src/comedi_backend.cpp src/supervisor.cpp src/timing.cpp
          src/loop.cpp src/realtime.cpp
          src/deploy.cpp src/deploy_sources.cpp src/deploy_report.cpp src/prediction.cpp
  DEPS pneuforce::plant pneuforce::controller pneuforce::sim pneuforce::db PkgConfig::COMEDI
       Threads::Threads nlohmann_json::nlohmann_json)
