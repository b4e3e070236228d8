# Every job an MLflow run, nested under one parent run per sweep (museum.jobs.tracking). Needs the extra:
#   pip install -e ".[mlflow]"
# uri '' is an embedded store, sqlite:///<cwd>/outputs/mlflow.db; or a server: tracking.uri=http://host:5000
name: mlflow
uri: ""
experiment: museum
log_episodes: false
