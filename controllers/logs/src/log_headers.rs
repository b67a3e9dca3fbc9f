//! The headers of the run's CSV logs other than `agents.csv` (`agent_log`): written by
//! the runner, read back by the MCAP export, one definition for both.

/// Header of `poses.csv`: every robot's true pose at the log period.
pub const POSES_HEADER: &str = "t,robot,x,y,psi";

/// Header of `contacts.csv`: each contact's start and end, with its peak force.
pub const CONTACTS_HEADER: &str = "t,event,a,b,peak_force_n,impact_speed";

/// Header of `wheels.csv`: every wheel at the log period.
pub const WHEELS_HEADER: &str = "t,robot,wheel,command,shaft_speed,slip,drive_force,normal_load,current,voltage";

/// Header of `faults.csv`: each fault's start and end.
pub const FAULTS_HEADER: &str = "t,event,fault,index,detail";

/// Header of `tracker.csv`: each robot the lab PC tracked in each frame, with the truth.
pub const TRACKER_HEADER: &str = "frame,exposed,delivered,robot,x,y,psi,true_x,true_y,true_psi,error";
