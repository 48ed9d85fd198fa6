from phongview.app.cli import run

run()
